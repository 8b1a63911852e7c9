# The two commands of the README: `make run` builds and starts feedtrack, `make test`
# runs every check CI runs, each stage's time in its log (tools/timed).
.PHONY: run test web web-test api-fuzz parquet-roundtrip sky-reference doctest image-test stress-test bench loadbench

run: web
	cargo run --release -p feedtrack -- serve

test:
	tools/timed cargo fmt --all --check
	tools/timed cargo clippy --workspace --all-targets --locked -- -D warnings
	tools/timed tools/check-layers.py --self-test
	tools/timed tools/check-md-refs.py --self-test
	tools/ensure-debian-deps.sh openssl
	tools/timed cargo test --workspace --locked
	tools/timed $(MAKE) stress-test
	tools/timed $(MAKE) doctest
	tools/timed $(MAKE) api-fuzz
	tools/timed $(MAKE) parquet-roundtrip
	tools/timed $(MAKE) sky-reference
	tools/timed $(MAKE) web-test
	tools/timed $(MAKE) image-test

# The dashboard, built into web/dist (served by `feedtrack serve` at /).
web: web/node_modules/.package-lock.json
	cd web && npm run build

web/node_modules/.package-lock.json: web/package-lock.json web/package.json
	tools/ensure-debian-deps.sh node
	cd web && npm ci --no-audit --no-fund

# The dashboard's lint (ESLint with typescript-eslint) and formatting (prettier), then its
# tests in Debian's headless Chromium against the real binary.
web-test: web
	cd web && npm run lint && npm run format:check
	tools/ensure-debian-deps.sh chromium
	# The binary as the Rust tests build it (their feature set): no second build after them.
	cargo test -p feedtrack --locked --no-run --test cli
	cd web && npm test

# schemathesis (PyPI) against the binary's own OpenAPI document, bounded (tools/api-fuzz.sh).
api-fuzz:
	cargo test -p feedtrack --locked --no-run --test cli
	tools/api-fuzz.sh

# The Parquet telemetry (simulate --format parquet, GET /runs/{id}/telemetry.parquet) read
# back with pyarrow (PyPI, into a venv of its own) and compared with the CSV value by value.
PARQUET_VENV ?= $(or $(CARGO_TARGET_DIR),target)/parquet-venv
PYARROW_VERSION = 26.0.1
parquet-roundtrip:
	cargo test -p feedtrack --locked --no-run --test cli
	@if ! "$(PARQUET_VENV)/bin/python" -c 'import sys, pyarrow; sys.exit(pyarrow.__version__ != "$(PYARROW_VERSION)")' 2>/dev/null; then \
		echo "parquet-roundtrip: installing pyarrow $(PYARROW_VERSION) into $(PARQUET_VENV)"; \
		python3 -m venv "$(PARQUET_VENV)" && \
		"$(PARQUET_VENV)/bin/pip" install --quiet --disable-pip-version-check "pyarrow==$(PYARROW_VERSION)"; \
	fi
	"$(PARQUET_VENV)/bin/python" tools/parquet-roundtrip.py

# The sky crate's astropy tables (server/sky/tests/data/, tools/sky_reference.py) made
# again by astropy (PyPI, pinned, into a venv of its own) and compared with the committed
# ones, so a table is never stale against its script or the profile's site; `make
# sky-reference REGENERATE=1` writes them instead. The Rust tests read the committed
# tables in `cargo test` without Python.
SKY_VENV ?= $(or $(CARGO_TARGET_DIR),target)/sky-venv
SKY_PINS = astropy==8.0.3 pyerfa==2.0.1.5 numpy==2.4.6 astropy-iers-data==0.2026.12.14.0.39.43
sky-reference:
	@if ! "$(SKY_VENV)/bin/python" -c 'import sys, importlib.metadata as m; sys.exit(any(m.version(p.split("==")[0]) != p.split("==")[1] for p in "$(SKY_PINS)".split()))' 2>/dev/null; then \
		echo "sky-reference: installing $(SKY_PINS) into $(SKY_VENV)"; \
		python3 -m venv "$(SKY_VENV)" && \
		"$(SKY_VENV)/bin/pip" install --quiet --disable-pip-version-check $(SKY_PINS); \
	fi
	"$(SKY_VENV)/bin/python" tools/sky_reference.py $(if $(REGENERATE),,--check)

# The shell blocks of README.md and docs/*.md run in order against the real binary, and the
# README's flags and subcommands against its --help (tools/doctest.py); first its
# self-test: a good fixture must pass, broken ones must fail.
doctest:
	cargo test -p feedtrack --locked --no-run --test cli
	tools/doctest.py --self-test
	tools/doctest.py --check-help README.md
	tools/doctest.py README.md docs/*.md

# The Dockerfile built and run by podman as an operator runs the image (tools/image-test.sh;
# root; installs podman, runc and debootstrap, and makes the base images, when missing).
image-test:
	tools/image-test.sh

# A 62 s run beside stress-ng (both CPUs busy, an fsyncing writer) on the built-in simulator
# and on the bus layout: every tick stored, nothing dropped, and an E-stop with the database
# held by another process (docs/SAFETY.md). Alone, so nothing but stress-ng competes.
stress-test:
	tools/ensure-debian-deps.sh stress-ng
	cargo test -p feedtrack --locked --test distributed -- --ignored --nocapture --test-threads 1 under_stress

bench:
	cargo bench -p feedtrack-control -p feedtrack-plant

# A minute of the 1 kHz loop without and with load, beside cyclictest (docs/PERFORMANCE.md).
loadbench:
	tools/loadbench.sh

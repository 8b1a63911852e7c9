# The two commands of the README: `make run` builds and starts feedtrack, `make test`
# runs every check CI runs.
.PHONY: run test bench loadbench

run:
	cargo run --release -p feedtrack -- simulate --out out/paper

test:
	cargo fmt --all --check
	cargo clippy --workspace --all-targets --locked -- -D warnings
	cargo test --workspace --locked

bench:
	cargo bench -p feedtrack-control -p feedtrack-plant

# A minute of the 1 kHz loop without and with load, beside cyclictest (docs/PERFORMANCE.md).
loadbench:
	tools/loadbench.sh

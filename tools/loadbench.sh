#!/usr/bin/env bash
# The load benchmark of `feedtrack serve` (docs/PERFORMANCE.md, "Load"): a minute of the
# 1 kHz loop without load, then a minute with 50 WebSocket clients and a REST client
# polling /status as fast as it can, each beside cyclictest. About 2.5 minutes.
#
#   tools/loadbench.sh [--seconds N] [--clients N] [--json FILE] [--cyclictest-cpu N]
#
# Prints a markdown table and writes JSON (default out/loadbench/loadbench.json). Needs
# cyclictest (Debian rt-tests; installed here with apt-get if missing) and root, or the
# rights to SCHED_FIFO and mlockall, for the loop and cyclictest to run as they would in
# the control room.
set -euo pipefail
cd "$(dirname "$0")/.."

fail() {
    echo "loadbench: $*" >&2
    exit 1
}

if ! command -v cyclictest >/dev/null 2>&1; then
    echo "loadbench: cyclictest is missing; installing the Debian package rt-tests" >&2
    if [ "$(id -u)" -eq 0 ]; then
        sudo=()
    elif command -v sudo >/dev/null 2>&1; then
        sudo=(sudo)
    else
        fail "cyclictest is missing, this is not root and there is no sudo: install rt-tests"
    fi
    command -v apt-get >/dev/null 2>&1 || fail "cyclictest is missing and there is no apt-get: install rt-tests"
    if ! "${sudo[@]}" apt-get install -y rt-tests >&2; then
        "${sudo[@]}" apt-get update >&2 || fail "apt-get update failed"
        "${sudo[@]}" apt-get install -y rt-tests >&2 || fail "apt-get install rt-tests failed"
    fi
    command -v cyclictest >/dev/null 2>&1 || fail "rt-tests is installed but cyclictest is not on PATH"
fi
if [ "$(id -u)" -ne 0 ]; then
    echo "loadbench: not root — SCHED_FIFO and mlockall may be refused (cyclictest then fails)" >&2
fi

cargo build --release --locked -p feedtrack --bin feedtrack --example loadbench
exec cargo run --release --locked -q -p feedtrack --example loadbench -- "$@"

#!/usr/bin/env bash
# Installs from Debian's packages what a make target needs and the machine lacks:
# `node` (Node.js and npm, to build the dashboard), `chromium` (for its browser tests) and
# `stress-ng` (for `make stress-test`) and `openssl` (the bus certificates' independent
# check in the bus crate's tests).
# Usage: tools/ensure-debian-deps.sh node|chromium|stress-ng|openssl... Fails loudly when it
# cannot.
set -euo pipefail

missing=()
for need in "$@"; do
    case $need in
    node)
        command -v node >/dev/null 2>&1 || missing+=(nodejs)
        command -v npm >/dev/null 2>&1 || missing+=(npm)
        ;;
    chromium) [[ -x /usr/bin/chromium ]] || missing+=(chromium) ;;
    stress-ng) command -v stress-ng >/dev/null 2>&1 || missing+=(stress-ng) ;;
    openssl) command -v openssl >/dev/null 2>&1 || missing+=(openssl) ;;
    *)
        echo "error: unknown requirement $need" >&2
        exit 2
        ;;
    esac
done
if ((${#missing[@]} == 0)); then
    exit 0
fi

echo "installing Debian packages: ${missing[*]}" >&2
sudo=()
if [[ $(id -u) -ne 0 ]]; then
    if ! command -v sudo >/dev/null 2>&1; then
        echo "error: need root or sudo to install ${missing[*]}" >&2
        exit 1
    fi
    sudo=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -qq
"${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
for p in "${missing[@]}"; do
    if { [[ $p == chromium ]] && [[ ! -x /usr/bin/chromium ]]; } ||
        { [[ $p == nodejs ]] && ! command -v node >/dev/null; } ||
        { [[ $p == stress-ng ]] && ! command -v stress-ng >/dev/null; } ||
        { [[ $p == openssl ]] && ! command -v openssl >/dev/null; }; then
        echo "error: $p did not install" >&2
        exit 1
    fi
done

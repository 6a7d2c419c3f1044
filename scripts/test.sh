#!/usr/bin/env bash
# Install what the tests need (from Debian: Chromium for the browser tests, gcc and the
# Cortex-M4 cross compiler for the C header tests; the Python test and docs extras), build
# the documentation with warnings as errors (every cross-reference checked, the examples
# gallery run), then run the tests.
set -euo pipefail
cd "$(dirname "$0")/.."
missing=()
command -v chromium >/dev/null 2>&1 || missing+=(chromium)
command -v cc >/dev/null 2>&1 || missing+=(gcc)
command -v arm-none-eabi-gcc >/dev/null 2>&1 || missing+=(gcc-arm-none-eabi)
if [ ${#missing[@]} -gt 0 ]; then
    if [ "$(id -u)" = 0 ]; then apt_get="apt-get"; else apt_get="sudo apt-get"; fi
    $apt_get update -qq
    DEBIAN_FRONTEND=noninteractive $apt_get install -y -qq "${missing[@]}" >/dev/null
fi
python3 -m pip install -q -e '.[test,docs]'
python3 -m ruff check ngpca app tests benchmarks scripts examples docs
rm -rf docs/_build docs/api/generated docs/auto_examples
python3 -m sphinx -W --keep-going -n -q -b html docs docs/_build/html
python3 -m pytest -q "$@"  # last, so that its summary closes the output

#!/usr/bin/env bash
# Install what the tests need (Chromium and gcc from Debian, the Python test extras) and run them.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v chromium >/dev/null 2>&1; then
    if [ "$(id -u)" = 0 ]; then apt_get="apt-get"; else apt_get="sudo apt-get"; fi
    $apt_get update -qq
    DEBIAN_FRONTEND=noninteractive $apt_get install -y -qq chromium >/dev/null
fi
if ! command -v cc >/dev/null 2>&1; then  # the C header tests compile with the system cc
    if [ "$(id -u)" = 0 ]; then apt_get="apt-get"; else apt_get="sudo apt-get"; fi
    $apt_get update -qq
    DEBIAN_FRONTEND=noninteractive $apt_get install -y -qq gcc >/dev/null
fi
python3 -m pip install -q -e '.[test]'
python3 -m ruff check ngpca app tests benchmarks
python3 -m pytest -q "$@"

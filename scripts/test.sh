#!/usr/bin/env bash
# Every test of the project, after installing what they need (idempotent):
# Rust unit, integration and doc tests, then the Python suite against a fresh build.
# Python work happens in ./.venv (system packages visible), so the test build never
# replaces an fshv installed elsewhere.
set -euo pipefail
cd "$(dirname "$0")/.."
export PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_ROOT_USER_ACTION=ignore
[ -x .venv/bin/python ] || python3 -m venv --system-site-packages .venv
py=.venv/bin/python
$py -m pip install --quiet "maturin>=1.7,<2"
$py -m pip install --quiet -e ".[test]"
cargo test --workspace --exclude fshv-py --quiet
# no_std proof: a #![no_std] #![no_main] binary using the controllers must link and run
cargo build --quiet -p fshv-firmware-check --profile firmware --features firmware
target/firmware/fshv-firmware-check
cargo build --quiet -p fshv-core --no-default-features
cargo check --quiet -p fshv-core --benches --examples   # benches and examples still build
$py -m pytest -q "$@"

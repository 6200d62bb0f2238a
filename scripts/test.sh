#!/usr/bin/env bash
# Every test of the project, after installing what they need (idempotent):
# Rust unit, integration and doc tests, then the Python suite against a fresh build.
set -euo pipefail
cd "$(dirname "$0")/.."
export PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_ROOT_USER_ACTION=ignore
python3 -m pip install --quiet "maturin>=1.7,<2"
python3 -m pip install --quiet -e ".[test]"
cargo test --workspace --exclude fshv-py --quiet
python3 -m pytest -q

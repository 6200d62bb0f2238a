#!/usr/bin/env bash
# Every test and quality gate of the project, after installing what they need
# (idempotent): formatters and linters first (cheap, fail fast), then the Rust unit,
# integration and doc tests (std and no_std), then the Python suite and doctests
# against a fresh build. Python work happens in ./.venv (system packages visible), so
# the test build never replaces an fshv installed elsewhere.
#   bash scripts/test.sh            everything
#   bash scripts/test.sh -k sea     extra arguments go to pytest
#   FSHV_SKIP_DOCS=1 bash scripts/test.sh    without the documentation site (scripts/docs.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
export PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_ROOT_USER_ACTION=ignore
[ -x .venv/bin/python ] || python3 -m venv --system-site-packages .venv
py=.venv/bin/python
step() { printf '\n== %s\n' "$*"; }

extras=test,lint
[ "${FSHV_SKIP_DOCS:-0}" = 1 ] || extras=$extras,docs
step "install (maturin, the package with its $extras extras)"
$py -m pip install --quiet "maturin>=1.7,<2"
$py -m pip install --quiet -e ".[$extras]"
rustup component list --installed 2>/dev/null | grep -q '^rustfmt' || rustup component add rustfmt
rustup component list --installed 2>/dev/null | grep -q '^clippy' || rustup component add clippy

step "format and lint: rustfmt, ruff"
cargo fmt --all --check
$py -m ruff format --check python tests benches scripts examples/python docs
$py -m ruff check python tests benches scripts examples/python docs

step "layers: lint-imports (the contracts in pyproject.toml)"
.venv/bin/lint-imports --no-cache

step "clippy (all targets, warnings are errors)"
cargo clippy --workspace --all-targets --quiet -- -D warnings
# the firmware's build too: code only the simulator uses must not linger there unused
cargo clippy -p fshv-core --no-default-features --all-targets --quiet -- -D warnings

step "Rust tests (std), rustdoc without warnings"
cargo test --workspace --exclude fshv-py --quiet
# the sensors' 10^7 normals (KS, 4σ tail, correlations): ignored unoptimised, run here
cargo test -p fshv-core --release --quiet --test normals
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet

step "Rust tests without std (what firmware builds)"
cargo test -p fshv-core --no-default-features --quiet
# no_std proof: a #![no_std] #![no_main] binary using the controllers must link and run
cargo build --quiet -p fshv-firmware-check --profile firmware --features firmware
target/firmware/fshv-firmware-check
cargo check --quiet -p fshv-core --benches --examples # benches and examples still build

step "stubs: fshv/_core.pyi against the compiled module"
$py -m mypy.stubtest fshv._core

if [ "${FSHV_SKIP_DOCS:-0}" != 1 ]; then
    # the site, its gallery run and its API pages; tests/test_docs.py checks the result
    step "docs: bash scripts/docs.sh (FSHV_SKIP_DOCS=1 skips it and tests/test_docs.py)"
    FSHV_DOCS_INSTALLED=1 bash scripts/docs.sh
fi

step "Python tests and doctests"
$py -m pytest -q --doctest-modules python/fshv tests "$@"

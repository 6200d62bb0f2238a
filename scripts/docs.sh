#!/usr/bin/env bash
# The documentation site into docs/_build/html, after installing what it needs
# (idempotent, in ./.venv as scripts/test.sh does): Sphinx with pydata-sphinx-theme,
# numpydoc, myst-parser (docs/*.md) and sphinx-gallery (examples/python/plot_*.py, every
# example run), the API pages generated from the installed package (docs/_ext/fshv_api.py),
# and the Rust crate's rustdoc copied in as html/rust/. Warnings are errors (-W
# --keep-going: every warning is reported before the build fails) and cross-references
# are checked (-n). A fresh environment each time (-E), so no warning hides in a cache.
#   bash scripts/docs.sh              install, build; open docs/_build/html/index.html
#   bash scripts/docs.sh -j 2         extra arguments go to sphinx-build
# FSHV_DOCS_INSTALLED=1 skips the install (scripts/test.sh has just done it);
# FSHV_DOCS_RUST=0 skips cargo doc.
set -euo pipefail
cd "$(dirname "$0")/.."
export PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_ROOT_USER_ACTION=ignore
[ -x .venv/bin/python ] || python3 -m venv --system-site-packages .venv
py=.venv/bin/python
step() { printf '\n== %s\n' "$*"; }

if [ "${FSHV_DOCS_INSTALLED:-0}" != 1 ]; then
    step "install (maturin, the package with its docs extra)"
    $py -m pip install --quiet "maturin>=1.7,<2"
    $py -m pip install --quiet -e ".[docs]"
fi

start=$(date +%s)
out=docs/_build/html
step "sphinx-build -E -n -W --keep-going: docs -> $out"
# every example runs anyway: no page of a removed name or example survives a rebuild
rm -rf "$out" docs/auto_examples
rc=0
# figures are written, never shown: no display needed
MPLBACKEND=Agg $py -m sphinx -b html -E -n -W --keep-going -q \
    -d docs/_build/doctrees docs "$out" "$@" || rc=$?

if [ "${FSHV_DOCS_RUST:-1}" != 0 ] && command -v cargo >/dev/null; then
    step "cargo doc -p fshv-core --no-deps -> $out/rust"
    # the same flags as scripts/test.sh's cargo doc, so an up-to-date build is reused
    RUSTDOCFLAGS="-D warnings" cargo doc -p fshv-core --no-deps --quiet
    rm -rf "$out/rust"
    cp -r target/doc "$out/rust"
fi
if [ "$rc" != 0 ]; then
    printf 'docs: sphinx-build failed (exit %d; the warnings above), in %d s\n' "$rc" \
        $(($(date +%s) - start)) >&2
    exit "$rc"
fi
printf 'docs: %s/index.html in %d s\n' "$out" $(($(date +%s) - start))

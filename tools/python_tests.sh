#!/usr/bin/env bash
# The Python package (crates/terralearn_py): build the extension into a
# virtualenv under the cargo target folder and run its pytest suite.
# Called by .ci/run after `cargo test --workspace`, whose target folder and
# dev profile it reuses (only pyo3 and terralearn_py are compiled again),
# and whose `terralearn` binary the CLI comparisons run.
# Skips (exit 0) with a message when python3 is missing or pip cannot get
# maturin and pytest from PyPI; everything else failing fails CI.
set -euo pipefail
cd "$(dirname "$0")/.."
target="${CARGO_TARGET_DIR:-$PWD/target}"
case "$target" in /*) ;; *) target="$PWD/$target" ;; esac
if ! command -v python3 >/dev/null 2>&1; then
    echo "python tests skipped: no python3 on PATH"
    exit 0
fi
venv="$target/py-venv"
if [ ! -x "$venv/bin/python" ]; then
    # System site packages: numpy / scikit-learn already installed are reused.
    python3 -m venv --system-site-packages "$venv"
fi
py="$venv/bin/python"
need="maturin>=1.10,<2 pytest numpy scikit-learn libsvm-official pillow"
if ! "$py" -m pip install -q --disable-pip-version-check --timeout 20 --retries 1 $need >/dev/null 2>&1; then
    if ! "$py" -c "import maturin, pytest, numpy" >/dev/null 2>&1; then
        echo "python tests skipped: pip could not install $need from PyPI"
        exit 0
    fi
fi
export VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH" CARGO_TARGET_DIR="$target"
(cd crates/terralearn_py && maturin develop --profile dev --quiet)
export TERRALEARN_BIN="$target/debug/terralearn"
[ -x "$TERRALEARN_BIN" ] || unset TERRALEARN_BIN
"$py" -m pytest -q -p no:cacheprovider crates/terralearn_py/tests

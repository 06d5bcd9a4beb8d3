#!/usr/bin/env bash
# Builds the Python bindings with maturin into a venv and runs their tests.
#
#   crates/ambidex-py/test.sh
#
# The venv (with maturin from PyPI, pinned) is target/py-venv; the wheel goes to target/wheels.
# Exits non-zero if the build or a test fails. CI (.ci/run) calls it as is.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
target="${CARGO_TARGET_DIR:-$repo/target}"
[[ "$target" = /* ]] || target="$repo/$target"
venv="$target/py-venv"

if [[ ! -x "$venv/bin/maturin" ]]; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check maturin==1.16.0
fi
rm -rf "$target/wheels"
"$venv/bin/maturin" build --release --strip --quiet -m "$here/Cargo.toml" -o "$target/wheels"
"$venv/bin/pip" install --quiet --disable-pip-version-check --force-reinstall --no-deps \
    "$target"/wheels/ambidex-*.whl
(cd "$repo" && cargo build --release --quiet -p ambidex-cli)
AMBIDEX_BIN="$target/release/ambidex" "$venv/bin/python" -m unittest discover -v \
    -s "$here/tests" -p "test_*.py"

#!/usr/bin/env bash
# Cross-check ambidex against Pinocchio (fk, dynamics) and MuJoCo (dynamics): set up the venv,
# build the release binary, run the check.
#
#   tools/crosscheck/run.sh                  # shared models + fixtures, fk and dynamics
#   tools/crosscheck/run.sh --only fk        # any pinocchio_check.py option or URDF files
#
# Exits with the checker's status (0 all within tolerance, 1 a mismatch, 2 a usage error), or
# non-zero if setup or the build fails. Works from any directory; CI runs it as is.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"

"$here/setup.sh"
(cd "$repo" && cargo build --release -p ambidex-cli)

target="${CARGO_TARGET_DIR:-$repo/target}"
[[ "$target" = /* ]] || target="$repo/$target"
exec "$here/.venv/bin/python" "$here/pinocchio_check.py" --fixtures --mujoco \
    --ambidex "$target/release/ambidex" "$@"

#!/usr/bin/env bash
# Create tools/crosscheck/.venv with the pinned Pinocchio (PyPI `pin`), MuJoCo and numpy.
#
# Idempotent: when the venv exists and was installed from the current requirements.txt it prints
# nothing and exits 0. PYTHON overrides the interpreter used to create the venv (default python3).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
venv="$here/.venv"
req="$here/requirements.txt"
stamp="$venv/.crosscheck-requirements"

# Already set up from these exact pins, and the packages still import: nothing to do.
if [[ -x "$venv/bin/python" && -f "$stamp" ]] && cmp -s "$req" "$stamp" \
    && "$venv/bin/python" -c 'import pinocchio, mujoco, numpy' 2>/dev/null; then
    exit 0
fi

echo "crosscheck setup: creating $venv" >&2
rm -rf "$venv"
"${PYTHON:-python3}" -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-input -r "$req"
"$venv/bin/python" -c 'import pinocchio, mujoco, numpy; print("crosscheck setup: pin", pinocchio.__version__, "mujoco", mujoco.__version__, "numpy", numpy.__version__)' >&2
cp "$req" "$stamp"

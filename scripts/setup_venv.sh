#!/usr/bin/env bash
# Creates the Python test environment .venv (fmpy, pytest and their dependencies, pinned in
# scripts/requirements.txt). Does nothing when .venv already holds exactly those pins for this
# Python; rebuilds it when the pins or the Python change.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$root/.venv"
requirements="$root/scripts/requirements.txt"
python="${PYTHON:-python3}"

# What the environment was made from: the pins and the interpreter.
wanted="$(sha256sum "$requirements" | cut -d' ' -f1) $("$python" -c 'import sys; print(sys.version.split()[0])')"
stamp="$venv/.vehsim-requirements"

if [[ -f "$stamp" && "$(cat "$stamp")" == "$wanted" ]] &&
    "$venv/bin/python" -c 'import fmpy, pytest, numpy' 2>/dev/null; then
    echo "setup_venv: $venv is up to date"
    exit 0
fi

echo "setup_venv: creating $venv"
rm -rf "$venv"
"$python" -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-input \
    --requirement "$requirements"
"$venv/bin/python" -c 'import fmpy, pytest, numpy; print("setup_venv: fmpy", fmpy.__version__, "pytest", pytest.__version__, "numpy", numpy.__version__)'
echo "$wanted" > "$stamp"

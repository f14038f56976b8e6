#!/usr/bin/env bash
# Creates the Python test environment .venv (fmpy, pytest and their dependencies, pinned in
# scripts/requirements.txt). Does nothing when .venv already holds exactly those pins for this
# Python; installs changed pins into it in place; makes it anew when the Python changed or the
# environment is broken.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$root/.venv"
requirements="$root/scripts/requirements.txt"
python="${PYTHON:-python3}"

python_version="$("$python" -c 'import sys; print(sys.version.split()[0])')"
# What the environment was made from: the pins and the interpreter.
wanted="$(sha256sum "$requirements" | cut -d' ' -f1) $python_version"
stamp="$venv/.vehsim-requirements"

imports_work() {
    "$venv/bin/python" -c 'import fmpy, pytest, numpy' 2>/dev/null
}

if [[ -f "$stamp" && "$(cat "$stamp")" == "$wanted" ]] && imports_work; then
    echo "setup_venv: $venv is up to date"
    exit 0
fi

venv_version="$("$venv/bin/python" -c 'import sys; print(sys.version.split()[0])' 2>/dev/null || true)"
if [[ "$venv_version" != "$python_version" ]]; then
    echo "setup_venv: creating $venv (Python $python_version)"
    rm -rf "$venv"
    "$python" -m venv "$venv"
else
    echo "setup_venv: installing changed pins into $venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-input \
    --requirement "$requirements"
imports_work || { echo "setup_venv: fmpy, pytest or numpy does not import in $venv" >&2; exit 1; }
"$venv/bin/python" -c 'import fmpy, pytest, numpy; print("setup_venv: fmpy", fmpy.__version__, "pytest", pytest.__version__, "numpy", numpy.__version__)'
echo "$wanted" > "$stamp"

#!/usr/bin/env bash
# Usage: python/build.sh VENV
# Makes a virtual environment at VENV, installs maturin (from the Python package registry)
# into it, builds reach's abi3 wheel with the lean `wheel` profile, and installs the wheel
# there with numpy and pytest. Then: VENV/bin/python -m pytest python/tests
set -euo pipefail
if [ $# -ne 1 ]; then
    echo "usage: $0 VENV" >&2
    exit 2
fi
venv=$1
here=$(cd "$(dirname "$0")" && pwd)
python=${PYTHON:-python3}

"$python" -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
    "maturin>=1.9.4,<2" "numpy>=1.21" pytest

wheels=$(mktemp -d)
trap 'rm -rf "$wheels"' EXIT
# --compatibility linux: a wheel for this machine (no manylinux audit, which would need
# patchelf); -i: the venv's interpreter only.
"$venv/bin/maturin" build --manifest-path "$here/Cargo.toml" --profile wheel \
    --interpreter "$venv/bin/python" --compatibility linux --out "$wheels"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --force-reinstall \
    --no-deps "$wheels"/*.whl
"$venv/bin/python" -c "import reach; print('reach', reach.__version__, 'installed in $venv')"

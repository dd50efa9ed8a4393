#!/bin/sh
# The image's install steps, also replayed by tests/test_container.py in a fresh venv:
# a virtual environment, the project from its pyproject (with the Dask extra), the kernels
# compiled into Numba's cache.   usage: install.sh VENV SOURCE_DIR
set -eu
venv="$1"
src="$2"
python3 -m venv "$venv"
"$venv/bin/pip" install --no-cache-dir --quiet "$src[dask]"
"$venv/bin/snoflo" warmup

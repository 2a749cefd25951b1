#!/bin/bash
# `pip install ./python` into a fresh virtual environment that sees Debian's python3-zmq, python3-h5py and
# python3-numpy (--system-site-packages), offline (--no-index: no registry is asked; --no-build-isolation:
# Debian's setuptools builds it, nothing is downloaded), then imports the installed package (not the source
# tree) and runs the package tests that need no simulation with it.
# Usage: test_install.sh RUNOUTD REPO
set -euo pipefail
runoutd="$(realpath "$1")"
repo="$(realpath "$2")"
dir="$(mktemp -d /tmp/runout-pyinstall-XXXXXX)"
trap 'rm -rf "${dir}"' EXIT
/usr/bin/python3 -m venv --system-site-packages "${dir}/env"
# A copy: pip builds in the source folder with --no-build-isolation and must not leave build/ in the repo.
cp -r "${repo}/python" "${dir}/src"
PIP_NO_INDEX=1 "${dir}/env/bin/pip" install --quiet --no-build-isolation --no-index --disable-pip-version-check \
  "${dir}/src"
cd "${dir}"
where="$("${dir}/env/bin/python" -c 'import runout; print(runout.__file__)')"
echo "installed: ${where}"
[[ "${where}" == "${dir}/env/"* ]] || { echo "runout was not imported from the venv"; exit 1; }
"${dir}/env/bin/python" -c 'import runout, zmq, h5py, numpy; print(runout.__version__, zmq.__version__, h5py.__version__)'
RUNOUT_TEST_INSTALLED=1 "${dir}/env/bin/python" "${repo}/tests/python/test_client.py" "${runoutd}" \
  Errors.test_every_protocol_code_has_a_family Errors.test_no_server_is_unavailable Keys

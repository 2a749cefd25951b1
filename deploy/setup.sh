#!/usr/bin/env bash
# Installs the Debian 12 packages that runout's build, tests and examples need, then configures and builds
# one CMake preset. Idempotent: when every package is already installed apt is not touched at all, so a
# re-run is fast and works offline.
#
# Usage: deploy/setup.sh [--no-build] [--preset NAME]
#   --no-build     install packages only
#   --preset NAME  configure/build preset from CMakePresets.json (default: release)
# Runs as root, or through sudo when not root. LIGGGHTS (benchmark peer only) is installed by
# bench/peers/run_liggghts.sh, not here.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libcgal-dev libgmp-dev libmpfr-dev libboost-dev
  nlohmann-json3-dev libhdf5-dev hdf5-tools
  libzmq3-dev cppzmq-dev libsodium-dev
  libsqlite3-dev sqlite3 libcli11-dev
  libgtest-dev libgmock-dev clang-format
  clang libclang-rt-14-dev  # libFuzzer (-fsanitize=fuzzer) for bench/fuzz.sh and ctest fuzz_smoke
  python3 python3-zmq python3-h5py python3-numpy gnuplot-nox
  iproute2  # ip netns for the remote_backend test (tests/remote/remote_test.sh)
  python3-venv python3-setuptools python3-wheel python3-matplotlib
)

build=1
preset=release
while (($#)); do
  case "$1" in
    --no-build) build=0; shift ;;
    --preset) preset="${2:?--preset needs a name}"; shift 2 ;;
    --preset=*) preset="${1#--preset=}"; shift ;;
    -h|--help) sed -n '2,10p' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) echo "setup.sh: unknown argument '$1' (try --help)" >&2; exit 2 ;;
  esac
done

as_root=()
if [[ "$(id -u)" -ne 0 ]]; then
  if ! command -v sudo >/dev/null 2>&1; then
    echo "setup.sh: not root and sudo is not installed" >&2
    exit 1
  fi
  as_root=(sudo)
fi

missing=()
for p in "${packages[@]}"; do
  status="$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null || true)"
  if [[ "${status}" != "installed" ]]; then missing+=("$p"); fi
done

if ((${#missing[@]})); then
  echo "setup.sh: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  "${as_root[@]}" apt-get update
  "${as_root[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
else
  echo "setup.sh: all ${#packages[@]} packages already installed"
fi

# Slurm and munge for the Slurm backend's test cluster (tests/slurm/, docs/slurm-test-cluster.md). Their
# postinst scripts start the system daemons through invoke-rc.d unless /usr/sbin/policy-rc.d forbids it;
# runout's tests run daemons of their own (tests/slurm/cluster.sh) and must not leave system ones
# running, so one that exits 101 is in place for this install only, as cluster.sh does.
slurm_packages=(slurmctld slurmd slurm-client munge)
slurm_missing=()
for p in "${slurm_packages[@]}"; do
  status="$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null || true)"
  if [[ "${status}" != "installed" ]]; then slurm_missing+=("$p"); fi
done
if ((${#slurm_missing[@]})); then
  echo "setup.sh: installing ${slurm_missing[*]} (system daemons not started)"
  own_policy=0
  if [[ ! -e /usr/sbin/policy-rc.d ]]; then
    printf '#!/bin/sh\nexit 101\n' | "${as_root[@]}" tee /usr/sbin/policy-rc.d >/dev/null
    "${as_root[@]}" chmod 755 /usr/sbin/policy-rc.d
    own_policy=1
  fi
  export DEBIAN_FRONTEND=noninteractive
  ((${#missing[@]})) || "${as_root[@]}" apt-get update
  slurm_rc=0
  "${as_root[@]}" apt-get install -y --no-install-recommends "${slurm_missing[@]}" || slurm_rc=$?
  ((own_policy)) && "${as_root[@]}" rm -f /usr/sbin/policy-rc.d
  ((slurm_rc == 0)) || { echo "setup.sh: installing ${slurm_missing[*]} failed" >&2; exit 1; }
fi

if ((build)); then
  cd "$(dirname "${BASH_SOURCE[0]}")/.."
  cmake --preset "${preset}"
  cmake --build --preset "${preset}" -j"$(nproc)"
fi

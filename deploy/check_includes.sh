#!/usr/bin/env bash
# Fails (exit 1, listing each offending line) when a source file includes against the module dependency
# direction of ARCHITECTURE.md:
#   engine/  may not include nlohmann, zmq, HDF5 (hdf5*, H5*), sqlite3, CLI11, proto/, server/, client/, shared/
#   proto/   may not include engine/, server/, client/, zmq
#   shared/  may not include engine/, proto/, server/, client/, zmq; HDF5 only inside shared/.../h5io/
# Usage: deploy/check_includes.sh [SOURCE_ROOT]   (default: the repository this script lives in)
set -euo pipefail

root="${1:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)}"
cd "${root}"

# module, forbidden include targets (extended regex), reason
modules=(engine proto shared)
declare -A forbidden=(
  [engine]='^(nlohmann/|zmq|cppzmq|hdf5|H5|sqlite3|CLI/|CLI11|proto/|server/|client/|shared/)'
  [proto]='^(engine/|server/|client/|zmq|cppzmq)'
  [shared]='^(engine/|proto/|server/|client/|zmq|cppzmq)'
)
declare -A reason=(
  [engine]='engine/ depends on the standard library, Eigen and CGAL only'
  [proto]='proto/ depends on shared/base and nlohmann-json only'
  [shared]='shared/ never depends on engine, proto, server, client or ZeroMQ'
)

offenders=0
report() {
  echo "$1" >&2
  offenders=$((offenders + 1))
}

# Prints "file:line:target" for every #include in the C/C++ sources under a folder.
includes_in() {
  local dir="$1"
  [[ -d "${dir}" ]] || return 0
  find "${dir}" -type f \( -name '*.h' -o -name '*.hpp' -o -name '*.hh' -o -name '*.hxx' -o -name '*.ipp' \
    -o -name '*.inl' -o -name '*.tpp' -o -name '*.c' -o -name '*.cc' -o -name '*.cpp' -o -name '*.cxx' \) \
    -print0 | sort -z | xargs -0 -r grep -nHE '^[[:space:]]*#[[:space:]]*include[[:space:]]*[<"]' || true
}

for module in "${modules[@]}"; do
  pattern="${forbidden[${module}]}"
  while IFS= read -r hit; do
    [[ -n "${hit}" ]] || continue
    file="${hit%%:*}"
    rest="${hit#*:}"
    line="${rest%%:*}"
    text="${rest#*:}"
    target="$(sed -E 's/^[[:space:]]*#[[:space:]]*include[[:space:]]*[<"]([^>"]*)[>"].*/\1/' <<<"${text}")"
    if [[ "${target}" =~ ${pattern} ]]; then
      report "${file}:${line}: #include <${target}>: ${reason[${module}]}"
    fi
    # HDF5 belongs to shared/h5io alone.
    if [[ "${module}" == shared && "${target}" =~ ^(hdf5|H5) && "${file}" != */h5io/* ]]; then
      report "${file}:${line}: #include <${target}>: HDF5 is used only inside shared/h5io"
    fi
  done < <(includes_in "${module}")
done

if ((offenders)); then
  echo "include direction broken: ${offenders} offending include(s)" >&2
  exit 1
fi
echo "include direction ok"

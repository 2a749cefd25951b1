#!/usr/bin/env bash
# Fails (exit 1, listing each offending line) when a source file includes against the module dependency
# direction of ARCHITECTURE.md:
#   engine/  may not include nlohmann, zmq, HDF5 (hdf5*, H5*), sqlite3, CLI11, proto/, server/, client/, shared/
#   proto/   may not include engine/, server/, client/, zmq
#   shared/  may not include engine/, proto/, server/, client/, zmq; HDF5 only inside shared/.../h5io/
#   pipeline/ may not include server/, client/, zmq (runoutd's workers, `runout run` and the benches share it)
# Usage: deploy/check_includes.sh [SOURCE_ROOT]   (default: the repository this script lives in)
set -euo pipefail

root="${1:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)}"
cd "${root}"

# module, forbidden include targets (extended regex), reason
modules=(engine proto shared pipeline)
declare -A forbidden=(
  [engine]='^(nlohmann/|zmq|cppzmq|hdf5|H5|sqlite3|CLI/|CLI11|proto/|server/|client/|shared/)'
  [proto]='^(engine/|server/|client/|zmq|cppzmq)'
  [shared]='^(engine/|proto/|server/|client/|zmq|cppzmq)'
  [pipeline]='^(server/|client/|zmq|cppzmq)'
)
declare -A reason=(
  [engine]='engine/ depends on the standard library, Eigen and CGAL only'
  [proto]='proto/ depends on shared/base and nlohmann-json only'
  [shared]='shared/ never depends on engine, proto, server, client or ZeroMQ'
  [pipeline]='pipeline/ is the job itself (engine, proto, analysis, h5io): no server, client or ZeroMQ'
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

# Splits one "file:line:#include <target>" hit into the globals file, line and target.
parse_hit() {
  local rest="${1#*:}"
  file="${1%%:*}"
  line="${rest%%:*}"
  target="$(sed -E 's/^[[:space:]]*#[[:space:]]*include[[:space:]]*[<"]([^>"]*)[>"].*/\1/' <<<"${rest#*:}")"
}

for module in "${modules[@]}"; do
  pattern="${forbidden[${module}]}"
  while IFS= read -r hit; do
    [[ -n "${hit}" ]] || continue
    parse_hit "${hit}"
    if [[ "${target}" =~ ${pattern} ]]; then
      report "${file}:${line}: #include <${target}>: ${reason[${module}]}"
    fi
    # HDF5 belongs to shared/h5io alone.
    if [[ "${module}" == shared && "${target}" =~ ^(hdf5|H5) && "${file}" != */h5io/* ]]; then
      report "${file}:${line}: #include <${target}>: HDF5 is used only inside shared/h5io"
    fi
  done < <(includes_in "${module}")
done

# --- client/: the CLI talks to the server over proto; only the local run links the engine.
while IFS= read -r hit; do
  [[ -n "${hit}" ]] || continue
  parse_hit "${hit}"
  if [[ "${target}" =~ ^(hdf5|H5) ]]; then
    report "${file}:${line}: #include <${target}>: client/ reads results through shared/h5io only"
  elif [[ "${target}" =~ ^(server/|engine/|pipeline/) ]]; then
    if [[ "${file}" != client/src/run_local.cpp || ! "${target}" =~ ^(pipeline/|engine/(scene|world)/) ]]; then
      report "${file}:${line}: #include <${target}>: client/ uses proto and shared; only run_local.cpp may use the pipeline and the engine's public headers"
    fi
  fi
done < <(includes_in client)

# --- engine/: internal layers, lowest first.
declare -A rank=([base]=0 [shape]=1 [world]=2 [narrow]=3 [broad]=4 [contact]=5 [diagnostics]=6 [step]=7 [scene]=8)
# Layer of a file of the engine tree (path relative to the root).
layer_of_file() {
  local f="$1"
  case "${f}" in
    engine/include/engine/world/solver.h) echo step ;;
    engine/include/engine/contact/*) echo world ;;
    engine/include/engine/*/*) local d="${f#engine/include/engine/}"; echo "${d%%/*}" ;;
    engine/src/*/*) local d="${f#engine/src/}"; echo "${d%%/*}" ;;
    *) echo "" ;;
  esac
}
# Layer of an include target seen from a file of layer $2 ("" when it is not the engine's).
layer_of_target() {
  local t="$1" from="$2"
  case "${t}" in
    engine/world/solver.h) echo step ;;
    engine/contact/*) echo world ;;
    engine/*/*) local d="${t#engine/}"; echo "${d%%/*}" ;;
    base/*|shape/*|world/*|narrow/*|broad/*|contact/*|diagnostics/*|step/*|scene/*) echo "${t%%/*}" ;;
    */*) echo "" ;;
    *.h) echo "${from}" ;;  # a header next to the file: same folder
    *) echo "" ;;
  esac
}
while IFS= read -r hit; do
  [[ -n "${hit}" ]] || continue
  parse_hit "${hit}"
  from="$(layer_of_file "${file}")"
  [[ -n "${from}" && -n "${rank[${from}]+x}" ]] || continue
  to="$(layer_of_target "${target}" "${from}")"
  [[ -n "${to}" && -n "${rank[${to}]+x}" ]] || continue
  if [[ "${file}" == engine/include/* && ! "${target}" =~ ^engine/ ]]; then
    report "${file}:${line}: #include \"${target}\": a public header includes the engine's internals"
  elif ((rank[${to}] > rank[${from}])); then
    report "${file}:${line}: #include \"${target}\": engine layer ${from} includes ${to}, which is above it"
  fi
done < <(includes_in engine)

if ((offenders)); then
  echo "include direction broken: ${offenders} offending include(s)" >&2
  exit 1
fi
echo "include direction ok"

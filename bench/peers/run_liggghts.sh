#!/usr/bin/env bash
# Runs the LIGGGHTS peer of runout's sphere scene (bench/peers/liggghts/in.column_sphere) serially and
# prints one line:
#   liggghts_particle_steps_per_s=<value> n=<atoms> steps=<steps> wall_s=<loop seconds>
# where value = atoms * steps / wall seconds of the timed run (LIGGGHTS' "Loop time" line of the last run).
#
# Usage: bench/peers/run_liggghts.sh [--steps N] [--keep-dir DIR] [-- extra liggghts args]
# Installs Debian's `liggghts` package when /usr/bin/liggghts is missing (root, or sudo).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
input="${here}/liggghts/in.column_sphere"
steps=""
keep_dir=""
extra=()

while (($#)); do
  case "$1" in
    --steps) steps="${2:?--steps needs a value}"; shift 2 ;;
    --keep-dir) keep_dir="${2:?--keep-dir needs a value}"; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    -h|--help) sed -n '2,9p' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) echo "run_liggghts.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done

if ! command -v liggghts >/dev/null 2>&1; then
  sudo_cmd=()
  if [[ "$(id -u)" -ne 0 ]]; then sudo_cmd=(sudo); fi
  echo "run_liggghts.sh: installing Debian package liggghts" >&2
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -q >&2
  "${sudo_cmd[@]}" apt-get install -y -q liggghts >&2
fi

if [[ -n "${keep_dir}" ]]; then
  mkdir -p "${keep_dir}"
  work="$(cd "${keep_dir}" && pwd)"
else
  work="$(mktemp -d)"
  trap 'rm -rf "${work}"' EXIT
fi

args=(-in "${input}" -log "${work}/log.liggghts" -echo none -screen none)
if [[ -n "${steps}" ]]; then args+=(-var nsteps "${steps}"); fi
args+=("${extra[@]}")

# Serial on purpose (one MPI rank): the comparison is per core. LIGGGHTS writes restart/dump files
# relative to the working directory, so run inside the scratch folder.
if ! (cd "${work}" && liggghts "${args[@]}"); then
  echo "run_liggghts.sh: liggghts failed; last lines of its log:" >&2
  tail -n 20 "${work}/log.liggghts" >&2 || true
  exit 1
fi

# "Loop time of 0.68 on 1 procs for 20000 steps with 600 atoms, finish time ..."
line="$(grep -E '^Loop time of [0-9.eE+-]+ on [0-9]+ procs for [0-9]+ steps with [0-9]+ atoms' \
  "${work}/log.liggghts" | tail -n 1 || true)"
if [[ -z "${line}" ]]; then
  echo "run_liggghts.sh: no 'Loop time' line in the LIGGGHTS log" >&2
  exit 1
fi
awk '{
  wall = $4; procs = $6; nsteps = $9; natoms = $12;
  if (nsteps == 0 || wall <= 0) { print "run_liggghts.sh: timed run has no steps" > "/dev/stderr"; exit 1 }
  printf "liggghts_particle_steps_per_s=%.6g n=%d steps=%d wall_s=%.6g\n", natoms * nsteps / wall, natoms, nsteps, wall
}' <<<"${line}"

#!/usr/bin/env bash
# Voronoi packed-phase throughput before and after a change, in one sitting: two runout_bench binaries
# (e.g. main before issue 10 and this branch), ROUNDS alternations of `--model voronoi --repeat 1` on the
# example column (3000 steps right after the release: the pile is still packed, every grain in contact),
# then per binary the median particle-steps/s and the stage times, with the list rebuild ("broad") shown
# apart from the rest of the step. The old binary timed the first list build inside its window, the new
# one before it: the "step without broad" column compares like with like.
#
# Usage: bench/before_after.sh OLD_RUNOUT_BENCH NEW_RUNOUT_BENCH [--rounds N] [--threads T]
#   --threads T is passed to the new binary only (the old one has no threads).
#   To build the old one: git worktree add /tmp/runout-old <commit> && cmake -S /tmp/runout-old
#   -B /tmp/runout-old/build -G Ninja -DCMAKE_BUILD_TYPE=Release && cmake --build /tmp/runout-old/build
#   --target runout_bench
set -euo pipefail

old="${1:?usage: before_after.sh OLD_RUNOUT_BENCH NEW_RUNOUT_BENCH [--rounds N] [--threads T]}"
new="${2:?usage: before_after.sh OLD_RUNOUT_BENCH NEW_RUNOUT_BENCH [--rounds N] [--threads T]}"
shift 2
rounds=3
threads=1
while (($#)); do
  case "$1" in
    --rounds) rounds="${2:?}"; shift 2 ;;
    --threads) threads="${2:?}"; shift 2 ;;
    *) echo "before_after.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
done
py=/usr/bin/python3
[[ -x "${py}" ]] || py=python3
work="$(mktemp -d)"
trap 'rm -rf "${work}"' EXIT
echo "host: $(hostname), $(nproc) cores; date: $(date -u +%Y-%m-%dT%H:%M:%SZ); ${rounds} rounds"
for ((i = 1; i <= rounds; ++i)); do
  "${old}" --model voronoi --repeat 1 --json >"${work}/old-${i}.json"
  "${new}" --model voronoi --repeat 1 --threads "${threads}" --json >"${work}/new-${i}.json"
done
"${py}" - "${work}" "${rounds}" <<'PY'
import json, statistics, sys
work, rounds = sys.argv[1], int(sys.argv[2])
for tag in ("old", "new"):
    ms = [json.load(open(f"{work}/{tag}-{i}.json"))["models"]["voronoi"] for i in range(1, rounds + 1)]
    pss = statistics.median(m["median_particle_steps_per_s"] for m in ms)
    st = [m["repeats"][0]["stage_s"] for m in ms]
    broad = statistics.median(s["broad"] for s in st)
    rest = statistics.median(sum(v for k, v in s.items() if k != "broad") for s in st)
    m0 = ms[0]
    print(f"{tag}: {m0['n_grains']} grains, {m0['steps']} steps: {pss:.4g} particle-steps/s; list rebuilds "
          f"{m0['repeats'][0]['rebuilds']} taking {broad:.3f} s; step without broad {rest:.3f} s "
          f"({m0['n_grains'] * m0['steps'] / rest:.4g} particle-steps/s)")
PY

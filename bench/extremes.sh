#!/usr/bin/env bash
# The full extremes matrix (tests/extremes/test_extremes.cpp with RUNOUT_EXTREMES_FULL=1): spheres at
# R_i/d 2..30 and Voronoi grains at 2..10, alpha 0.2..20, mu 0..1.2, e 0.01..1, capped at bench size
# (L^3 alpha <= 6000 for spheres, 300 for Voronoi), plus the small matrix CI runs (refusals, the time
# step and stiffness past their limits, slivers, aligned faces). Runs JOBS gtest shards side by side
# (GTEST_TOTAL_SHARDS), prints each shard's summary and writes the logs and JUnit XML beside them.
# Usage: bench/extremes.sh [BUILD_DIR] [OUT_DIR] [JOBS]   (defaults: build/release, out/extremes, nproc)
#        FILTER=gtest-filter bench/extremes.sh ...         (a part of the matrix, e.g. '*voronoi*')
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-${root}/build/release}"
out="${2:-${root}/out/extremes}"
jobs="${3:-$(nproc)}"
mkdir -p "${out}"
pids=()
for ((k = 0; k < jobs; ++k)); do
  RUNOUT_EXTREMES_FULL=1 GTEST_TOTAL_SHARDS="${jobs}" GTEST_SHARD_INDEX="${k}" \
    "${build}/tests/test_extremes" --gtest_filter="${FILTER:-*}" --gtest_output="xml:${out}/extremes.${k}.xml" \
    > "${out}/extremes.${k}.log" 2>&1 &
  pids+=($!)
done
rc=0
for p in "${pids[@]}"; do wait "${p}" || rc=1; done
for ((k = 0; k < jobs; ++k)); do
  echo "shard ${k}:"
  grep -E "^\[  (PASSED|FAILED) |^\[==========\] [0-9]+ tests|FAILED  \]" "${out}/extremes.${k}.log" || true
done
exit "${rc}"

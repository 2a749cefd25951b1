#!/usr/bin/env bash
# The full extremes matrix (tests/extremes/test_extremes.cpp with RUNOUT_EXTREMES_FULL=1): spheres at
# R_i/d 2..30 and Voronoi grains at 2..10, alpha 0.2..20, mu 0..1.2, e 0.01..1, capped at bench size
# (L^3 alpha <= 20000 for spheres, 2000 for Voronoi), plus the small matrix CI runs (refusals, the time
# step and stiffness past their limits, slivers, aligned faces). Prints gtest's summary and writes the
# full log and a JUnit XML beside it.
# Usage: bench/extremes.sh [BUILD_DIR] [OUT_DIR]   (defaults: build/release, out/extremes)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-${root}/build/release}"
out="${2:-${root}/out/extremes}"
mkdir -p "${out}"
RUNOUT_EXTREMES_FULL=1 "${build}/tests/test_extremes" --gtest_output="xml:${out}/extremes.xml" \
  2>&1 | tee "${out}/extremes.log" | grep -E "^\[  (PASSED|FAILED) |^\[==========\]|FAILED  \]"

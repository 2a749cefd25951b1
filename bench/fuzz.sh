#!/usr/bin/env bash
# Builds the libFuzzer harnesses of tests/fuzz/ (clang, -fsanitize=fuzzer,address,undefined; a build
# folder of its own) and runs each for a time or a number of executions. docs/fuzzing.md describes them.
#
# Usage: bench/fuzz.sh [--seconds N | --runs N] [--harness NAME]... [--build-dir DIR] [--no-build]
#   --seconds N    run each harness N seconds (default 60)
#   --runs N       run each harness for N executions (1e6 works too); with --seconds, whichever comes first
#   --harness NAME request_decoder, column_config or handlers; repeat for several (default: all three)
#   --build-dir    the fuzz build folder (default build/fuzz); its corpus/ keeps what the fuzzer found
#   --no-build     use the harnesses already built there
# Each run starts from the committed seeds (tests/fuzz/corpus/NAME) and every saved crash
# (tests/fuzz/regressions/NAME), which it replays first. A crash (or leak, timeout, out-of-memory) is
# copied into tests/fuzz/regressions/NAME/, where the ctest fuzz_replay.NAME replays it from then on:
# commit it with the fix. Prints one line per harness (executions, seconds, result) and exits 1 when any
# harness failed, 77 when clang or libFuzzer's runtime is missing (outside CI; in CI that is an error).
set -euo pipefail
# All in one function, read whole before it runs: editing this file while a long run is going on
# does not change that run.
main() {
  root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
  fuzz_src="${root}/tests/fuzz"

  seconds=60
  seconds_given=0
  runs=""
  harnesses=()
  build_dir="${root}/build/fuzz"
  build=1
  while (($#)); do
    case "$1" in
      --seconds) seconds="${2:?--seconds needs a number}"; seconds_given=1; shift 2 ;;
      --runs) runs="${2:?--runs needs a number}"; shift 2 ;;
      --harness) harnesses+=("${2:?--harness needs a name}"); shift 2 ;;
      --build-dir) build_dir="${2:?--build-dir needs a folder}"; shift 2 ;;
      --no-build) build=0; shift ;;
      -h|--help) sed -n '2,15p' "${BASH_SOURCE[0]}"; exit 0 ;;
      *) echo "fuzz.sh: unknown argument '$1' (try --help)" >&2; exit 2 ;;
    esac
  done
  ((${#harnesses[@]})) || harnesses=(request_decoder column_config handlers)
  for h in "${harnesses[@]}"; do
    [[ -f "${fuzz_src}/fuzz_${h}.cpp" ]] || { echo "fuzz.sh: no harness '${h}' (tests/fuzz/fuzz_${h}.cpp)" >&2; exit 2; }
  done
  if [[ -n "${runs}" ]]; then
    # libFuzzer's -runs wants an integer; accept 1e6.
    runs="$(awk -v r="${runs}" 'BEGIN { if (r + 0 < 1) exit 1; printf "%d", r + 0 }')" || {
      echo "fuzz.sh: --runs must be a positive number" >&2; exit 2; }
  fi

  missing() {
    echo "fuzz.sh: $1 (deploy/setup.sh installs clang and libclang-rt-14-dev)" >&2
    if [[ "${CI:-}" == "true" ]]; then exit 1; fi
    exit 77
  }
  command -v clang++ >/dev/null 2>&1 || missing "clang++ not found"
  runtime="$(clang++ -print-resource-dir)/lib/linux/libclang_rt.fuzzer-x86_64.a"
  [[ -f "${runtime}" ]] || missing "libFuzzer's runtime ${runtime} not found"

  if ((build)); then
    if [[ ! -f "${build_dir}/build.ninja" ]]; then
      cmake -S "${fuzz_src}" -B "${build_dir}" -G Ninja -DCMAKE_CXX_COMPILER=clang++ >/dev/null
    fi
    cmake --build "${build_dir}" -j "${FUZZ_BUILD_JOBS:-$(nproc)}" -- $(printf 'fuzz_%s ' "${harnesses[@]}") |
      grep -v '^\[' || true
    # grep ate the status of the build: check it.
    cmake --build "${build_dir}" -- $(printf 'fuzz_%s ' "${harnesses[@]}") >/dev/null
  fi

  # A 16 MB quarantine instead of ASan's 256 MB: still catches a use after a recent free, and the SQLite
  # store of the handlers harness then reuses warm memory (2 to 3 times more inputs per second).
  export ASAN_OPTIONS="${ASAN_OPTIONS:-quarantine_size_mb=16}"
  status=0
  summary=()
  for h in "${harnesses[@]}"; do
    exe="${build_dir}/fuzz_${h}"
    [[ -x "${exe}" ]] || { echo "fuzz.sh: ${exe} is not built" >&2; exit 1; }
    work="${build_dir}/corpus/${h}"
    artifacts="${build_dir}/artifacts/${h}"
    log="${build_dir}/logs/${h}.log"
    regressions="${fuzz_src}/regressions/${h}"
    mkdir -p "${work}" "${artifacts}" "$(dirname "${log}")" "${regressions}"
    rm -f "${artifacts}"/*
    limit=(-max_total_time="${seconds}")
    if [[ -n "${runs}" ]]; then
      limit=(-runs="${runs}")
      ((seconds_given)) && limit+=(-max_total_time="${seconds}")
    fi
    # Handler inputs are sessions of many requests; they get more room.
    max_len=4096
    extra=()
    if [[ "${h}" == handlers ]]; then
      max_len=8192
      # libFuzzer's entropic input scheduling spent a third of this harness's CPU time (its many features
      # times a corpus of sessions); plain scheduling runs 1.7 times more inputs per CPU second here.
      extra=(-entropic=0)
    fi
    echo "== ${h}: ${limit[*]} (log ${log})"
    start=$(date +%s)
    set +e
    # -reload=0: no other process adds to the corpus folder, so libFuzzer need not re-read it every second.
    # -report_slow_units=20 (the timeout): libFuzzer's default of 10 s writes a slow-unit artifact, which
    # counted as a failure here, for an input that only met a loaded machine (a 13 s unit at load 12-16
    # replayed in 0.40 s); an input slower than the timeout is still a failure (a timeout).
    "${exe}" "${limit[@]}" -max_len="${max_len}" -timeout=20 -report_slow_units=20 -rss_limit_mb=2048 \
      -print_final_stats=1 -reload=0 \
      "${extra[@]}" -dict="${fuzz_src}/dict/runout.dict" -artifact_prefix="${artifacts}/" \
      "${work}" "${fuzz_src}/corpus/${h}" "${regressions}" >"${log}" 2>&1
    rc=$?
    set -e
    elapsed=$(($(date +%s) - start))
    execs="$(sed -n 's/^stat::number_of_executed_units: *//p' "${log}" | tail -1)"
    [[ -n "${execs}" ]] || execs="$(sed -n 's/^Done \([0-9]*\) runs.*/\1/p' "${log}" | tail -1)"
    found=("${artifacts}"/*)
    if ((rc == 72)) && [[ ! -e "${found[0]}" ]]; then
      # libFuzzer's exit status after SIGINT: stopped early, nothing found.
      status=1
      result="interrupted (no crash)"
    elif ((rc != 0)) || [[ -e "${found[0]}" ]]; then
      status=1
      result="FAILED (exit ${rc})"
      for f in "${found[@]}"; do
        [[ -e "${f}" ]] || continue
        cp "${f}" "${regressions}/"
        result+=" saved tests/fuzz/regressions/${h}/$(basename "${f}")"
      done
      grep -E '^(==[0-9]+==ERROR|SUMMARY|fuzz invariant broken|  )' "${log}" | head -20 >&2 || true
      tail -5 "${log}" >&2
    else
      result="ok"
    fi
    line="$(printf '%-16s %12s executions %6s s  %s' "${h}" "${execs:-?}" "${elapsed}" "${result}")"
    echo "${line}"
    summary+=("${line}")
  done
  echo "== summary"
  printf '%s\n' "${summary[@]}"
  exit "${status}"
}
main "$@"
exit

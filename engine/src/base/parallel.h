// The thread split of the step. Every parallel loop of the engine is a static split of an index range
// (grains, grain pairs, candidate pairs) in which iteration k writes only slot k of its outputs, so the
// result cannot depend on which thread ran which iteration: no atomics, no reductions over floating-point
// values, no thread-dependent summation. Integer counters use OpenMP reductions (integer addition is
// associative, so their order does not matter either).
//
// OpenMP rather than oneTBB: Debian's g++ ships libgomp, so it adds no package to deploy/setup.sh; the
// loops are regular index ranges for which a static schedule is the natural fit and costs nothing to
// dispatch; and `num_threads(n)` per loop keeps the count a property of the Solver, not of the process.
#pragma once

#include <omp.h>

#include <utility>

namespace runout::engine {

/// The thread count to use for a requested count: n >= 1 as given, 0 the processors this process may
/// run on (its affinity mask: omp_get_num_procs).
inline int resolveThreads(int requested) { return requested > 0 ? requested : omp_get_num_procs(); }

/// A loop over fewer items than this runs on one thread: dispatching a parallel region costs a few
/// microseconds, about what integrating a few dozen grains costs. Low enough that the small scenes of the
/// thread-count test (tests/engine/step/test_solver_threads.cpp, 100 to 220 grains) run every loop split.
inline constexpr int kMinParallelItems = 64;

/// Threads for a loop of `items` iterations with `threads` available.
inline int loopThreads(int threads, long items) { return items < kMinParallelItems ? 1 : threads; }

/// Runs body(t, T) once on each of T threads (t = 0 .. T-1, T <= nt). nt <= 1 calls body(0, 1) on the
/// caller without entering the OpenMP runtime: even a one-thread parallel region allocates a team and
/// synchronises, which made a one-grain test step 50x slower.
template <class Body>
void parallelRun(int nt, Body&& body) {
  if (nt <= 1) {
    body(0, 1);
    return;
  }
#pragma omp parallel num_threads(nt)
  body(omp_get_thread_num(), omp_get_num_threads());
}

/// Inside parallelRun's body: wait until every thread of the team has reached it (no-op on one thread,
/// where the body runs outside any parallel region). For a loop whose second phase reads what other
/// threads wrote in the first: cheaper than a second parallel region (no fork, the team already spins).
inline void threadBarrier() {
#pragma omp barrier
}

/// Block t of T of the range [0, n): contiguous, in order, the blocks covering the range.
inline std::pair<long, long> blockOf(long n, int t, int T) { return {n * t / T, n * (t + 1) / T}; }

/// body(i) for every i in [0, n), split in contiguous blocks over loopThreads(threads, n) threads.
template <class Body>
void parallelFor(int threads, long n, Body&& body) {
  parallelRun(loopThreads(threads, n), [&](int t, int T) {
    const auto [lo, hi] = blockOf(n, t, T);
    for (long i = lo; i < hi; ++i) body(i);
  });
}

}  // namespace runout::engine

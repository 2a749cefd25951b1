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

#include <atomic>
#include <cstdint>
#include <memory>
#include <thread>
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

/// Point-to-point waits inside one parallel region, instead of a barrier: flag u is posted by the thread
/// that owns block u when it has done a phase of it, and a thread that needs that phase done waits for that
/// flag alone. Each region passes a new `gen` (increasing), so the flags need no reset. A barrier makes
/// every thread wait for the slowest at every phase: on the sphere split (docs/engine.md 17, "Sphere
/// threads 3") the phases are unequal per block (the first block has the floor's walls and the touching
/// pairs, the last the most grains), and the waits summed per phase were 12 to 16 us of a 70 us two-thread
/// step, although the blocks' totals were within 8 %. A post is one release store to its own cache line;
/// a wait spins on it (with a pause, yielding after a while: a descheduled poster on a shared machine).
class BlockFlags {
 public:
  void resize(int n) {
    if (n == n_) return;
    slot_ = std::make_unique<Slot[]>(static_cast<std::size_t>(n));
    n_ = n;
  }
  void post(int u, std::uint64_t gen) { slot_[u].v.store(gen, std::memory_order_release); }
  void wait(int u, std::uint64_t gen) const {
    for (int spin = 0; slot_[u].v.load(std::memory_order_acquire) < gen; ++spin) {
      if (spin < 4096) {
#if defined(__x86_64__) || defined(__i386__)
        __builtin_ia32_pause();
#endif
      } else {
        std::this_thread::yield();
      }
    }
  }

 private:
  struct alignas(64) Slot {
    std::atomic<std::uint64_t> v{0};
  };
  std::unique_ptr<Slot[]> slot_;
  int n_ = 0;
};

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

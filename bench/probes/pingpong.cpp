// Probe of the machine's core-to-core latency and OpenMP synchronisation costs, for judging a two-thread
// timing (docs/engine.md 17, "Sphere threads 3": on this VM the round trip reads either ~110 ns or
// ~375 ns depending on where the host placed the two vCPUs, and the sphere step's two-thread speed-up
// follows it). Not built by CMake: a standalone check.
//
//   g++ -O2 -fopenmp -pthread bench/probes/pingpong.cpp -o /tmp/pingpong && /tmp/pingpong
//
// Prints the round trip of one cache line bounced between two threads (an atomic written in turn), the
// cost of a two-thread `omp barrier`, and of an empty two-thread parallel region.
#include <omp.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>

namespace {

alignas(64) std::atomic<int> flag{0};

double seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main() {
  constexpr int kRounds = 200000;
  auto t0 = std::chrono::steady_clock::now();
  std::thread other([] {
    for (int i = 0; i < kRounds; ++i) {
      while (flag.load(std::memory_order_acquire) != 2 * i + 1) {
      }
      flag.store(2 * i + 2, std::memory_order_release);
    }
  });
  for (int i = 0; i < kRounds; ++i) {
    flag.store(2 * i + 1, std::memory_order_release);
    while (flag.load(std::memory_order_acquire) != 2 * i + 2) {
    }
  }
  other.join();
  std::printf("round trip %.0f ns\n", seconds(t0) / kRounds * 1e9);
  for (int rep = 0; rep < 2; ++rep) {
    constexpr int kBarriers = 100000;
    t0 = std::chrono::steady_clock::now();
#pragma omp parallel num_threads(2)
    {
      for (int i = 0; i < kBarriers; ++i) {
#pragma omp barrier
      }
    }
    std::printf("omp barrier %.0f ns\n", seconds(t0) / kBarriers * 1e9);
    constexpr int kRegions = 20000;
    t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < kRegions; ++i) {
#pragma omp parallel num_threads(2)
      { asm volatile(""); }
    }
    std::printf("omp region %.0f ns\n", seconds(t0) / kRegions * 1e9);
  }
}

#include "step/integrate.h"

#include <atomic>
#include <chrono>
#include <cmath>

#include "base/parallel.h"

namespace runout::engine {
namespace {

// Exact rotation of the body frame about its own axis k by the angle h * pi_k / I_k (one DLM sub-step).
inline void rotateAboutBodyAxis(int k, double h, const Vec3& inertia, Vec3& pi, Quat& q) {
  const double th = h * pi[k] / inertia[k];
  const double c = std::cos(th);
  const double s = std::sin(th);
  const int a = (k + 1) % 3;
  const int b = (k + 2) % 3;
  const double pa = pi[a];
  const double pb = pi[b];
  pi[a] = c * pa + s * pb;
  pi[b] = -s * pa + c * pb;
  Vec3 axis = Vec3::Zero();
  axis[k] = std::sin(0.5 * th);
  q = q * Quat(std::cos(0.5 * th), axis.x(), axis.y(), axis.z());
}

void refreshOmega(World& w, int threads) {
  const int n = w.size();
  parallelFor(threads, n, [&](long i) { updateGrainAngularVelocity(w, static_cast<int>(i)); });
}

void refreshGeometry(World& w, int threads) {
  if (w.shape != GrainShape::kSpheroPolyhedron) return;
  const int n = w.size();
  const ShapeTable& s = w.shapes;
  w.rot.resize(n);
  if (static_cast<int>(w.vert_world.size()) != s.vertCount()) w.vert_world.resize(s.vertCount());
  if (w.keep_normal_world && static_cast<int>(w.normal_world.size()) != s.faceCount())
    w.normal_world.resize(s.faceCount());
  parallelFor(threads, n, [&](long i) { updateGrainGeometry(w, static_cast<int>(i)); });
}

// The arrays of the sphere first half, read once per thread block.
struct SphereArrays {
  Vec3 *x, *v, *L, *omega, *force, *torque;
  const double *inv_mass, *mass;
  const Vec3* inertia;
  const std::uint8_t* frozen;
};

// The sphere first half on grains lo .. hi - 1 (integrateFirstHalf); Test: the drift test too (DriftTest),
// returning whether a grain is past. A template, so the loop without the test is the one it was (one
// thread: the test's branch and loads per grain were about 5 instructions a particle-step, callgrind).
// The arrays and scalars are parameters, so in registers: Eigen's packet stores may alias anything, so
// through `w` and the lambda's captures every pointer and scalar was reloaded after each store (about a
// third of the loop's instructions, callgrind).
template <bool Test>
bool sphereFirstHalf(const SphereArrays a, long lo, long hi, double hh, double step, bool zero, const Vec3 mg,
                     const Vec3* const x_ref, double half2) {
  Vec3* const x = a.x;
  Vec3* const v = a.v;
  Vec3* const L = a.L;
  Vec3* const omega = a.omega;
  Vec3* const force = a.force;
  Vec3* const torque = a.torque;
  const double* const inv_mass = a.inv_mass;
  const double* const mass = a.mass;
  const Vec3* const inertia = a.inertia;
  const std::uint8_t* const frozen = a.frozen;
  bool past = false;
  for (long i = lo; i < hi; ++i) {
    if (!(frozen && frozen[i])) {
      v[i] += hh * inv_mass[i] * force[i];
      x[i] += step * v[i];
      L[i] += hh * torque[i];
    }
    omega[i] = L[i] / inertia[i].x();
    if (zero) {
      force[i] = mass[i] * mg;
      torque[i].setZero();
    }
    if (Test && (x[i] - x_ref[i]).squaredNorm() > half2) past = true;
  }
  return past;
}

}  // namespace

void refreshDerived(World& w, int threads) {
  refreshGeometry(w, threads);
  refreshOmega(w, threads);
}

void integrateFirstHalf(World& w, double dt, const std::uint8_t* asleep, int threads, const Vec3* gravity,
                        DriftTest* drift, const GrainBlocks* blocks) {
  const int n = w.size();
  const double h = 0.5 * dt;
  const bool poly = w.shape == GrainShape::kSpheroPolyhedron;
  if (!poly) {
    // Spheres: omega = L / I in the same pass (what refreshDerived would do next, for every grain, asleep
    // ones included: the same bits), so the step streams the grain arrays once instead of twice and has one
    // parallel region fewer (integrate barely scaled on two threads). Rejected: omega = L * (1 / I), one
    // division less per grain but different bits. The external force reset in the same pass too (gravity):
    // the same expression on the same operands as the solver's own reset loop, one pass fewer.
    // The arrays and scalars into locals per thread block (sphereFirstHalf).
    const bool reset = gravity != nullptr;
    const Vec3 g = reset ? *gravity : Vec3::Zero();
    // The drift test's flag: set (never cleared) by any thread whose block has a grain past, so the
    // answer is the OR over blocks whatever the split; relaxed, it is read after the region's barrier.
    std::atomic<bool> moved{false};
    const SphereArrays a{w.x.data(),      w.v.data(),        w.L.data(),    w.omega.data(),   w.force.data(),
                         w.torque.data(), w.inv_mass.data(), w.mass.data(), w.inertia.data(), asleep};
    auto run = [&](long lo, long hi) {
      const bool past = drift ? sphereFirstHalf<true>(a, lo, hi, h, dt, reset, g, drift->x_ref, drift->half2)
                              : sphereFirstHalf<false>(a, lo, hi, h, dt, reset, g, nullptr, 0.0);
      if (past) moved.store(true, std::memory_order_relaxed);
    };
    if (blocks)  // the split's blocks, u = t, t + T, .. for a team smaller than asked (sphereSplit's rule)
      parallelRun(blocks->count, [&](int t, int T) {
        for (int u = t; u < blocks->count; u += T) {
          const auto t0 = std::chrono::steady_clock::now();
          run(blocks->grain[u], blocks->grain[u + 1]);
          if (blocks->busy_s)
            blocks->busy_s[u] += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        }
      });
    else
      parallelRun(loopThreads(threads, n), [&](int t, int T) {
        const auto [lo, hi] = blockOf(n, t, T);
        run(lo, hi);
      });
    if (drift) drift->moved = moved.load(std::memory_order_relaxed);
    return;
  }
  parallelFor(threads, n, [&](long i) {
    if (asleep && asleep[i]) return;
    w.v[i] += h * w.inv_mass[i] * w.force[i];
    w.x[i] += dt * w.v[i];
    w.L[i] += h * w.torque[i];
    Quat q = w.q[i];
    Vec3 pi = q.conjugate() * w.L[i];
    const Vec3& inertia = w.inertia[i];
    rotateAboutBodyAxis(0, h, inertia, pi, q);
    rotateAboutBodyAxis(1, h, inertia, pi, q);
    rotateAboutBodyAxis(2, dt, inertia, pi, q);
    rotateAboutBodyAxis(1, h, inertia, pi, q);
    rotateAboutBodyAxis(0, h, inertia, pi, q);
    q.normalize();
    w.q[i] = q;
  });
  refreshDerived(w, threads);
}

void sphereFirstHalfBlock(World& w, double dt, const std::uint8_t* asleep, const Vec3& gravity, long lo,
                          long hi) {
  const SphereArrays a{w.x.data(),      w.v.data(),        w.L.data(),    w.omega.data(),   w.force.data(),
                       w.torque.data(), w.inv_mass.data(), w.mass.data(), w.inertia.data(), asleep};
  sphereFirstHalf<false>(a, lo, hi, 0.5 * dt, dt, true, gravity, nullptr, 0.0);
}

bool sphereSecondHalfPredict(World& w, double dt, long lo, long hi, const Vec3* const x_ref, double half2) {
  // As sphereSecondHalf (no sleepers); then the next first half's kick and drift into locals, the same
  // expressions as sphereFirstHalf on the values it will read (force and torque are not changed between
  // the steps: the next reset comes after its kick). The margin covers any doubt about rounding.
  Vec3* const x = w.x.data();
  Vec3* const v = w.v.data();
  Vec3* const L = w.L.data();
  Vec3* const omega = w.omega.data();
  const Vec3* const force = w.force.data();
  const Vec3* const torque = w.torque.data();
  const double* const inv_mass = w.inv_mass.data();
  const Vec3* const inertia = w.inertia.data();
  const double hh = 0.5 * dt;
  const double safe2 = half2 * (1.0 - 1e-6);
  bool may = false;
  for (long i = lo; i < hi; ++i) {
    v[i] += hh * inv_mass[i] * force[i];
    L[i] += hh * torque[i];
    omega[i] = L[i] / inertia[i].x();
    const Vec3 vn = v[i] + hh * inv_mass[i] * force[i];
    const Vec3 xn = x[i] + dt * vn;
    if ((xn - x_ref[i]).squaredNorm() > safe2) may = true;
  }
  return may;
}

void sphereSecondHalf(World& w, double dt, const std::uint8_t* asleep, long lo, long hi) {
  // omega in the same pass, the arrays in locals, as in integrateFirstHalf
  Vec3* const v = w.v.data();
  Vec3* const L = w.L.data();
  Vec3* const omega = w.omega.data();
  const Vec3* const force = w.force.data();
  const Vec3* const torque = w.torque.data();
  const double* const inv_mass = w.inv_mass.data();
  const Vec3* const inertia = w.inertia.data();
  const std::uint8_t* const frozen = asleep;
  const double hh = 0.5 * dt;
  for (long i = lo; i < hi; ++i) {
    if (!(frozen && frozen[i])) {
      v[i] += hh * inv_mass[i] * force[i];
      L[i] += hh * torque[i];
    }
    omega[i] = L[i] / inertia[i].x();
  }
}

void integrateSecondHalf(World& w, double dt, const std::uint8_t* asleep, int threads,
                         const GrainBlocks* blocks) {
  const int n = w.size();
  const double h = 0.5 * dt;
  if (w.shape == GrainShape::kSphere) {
    if (blocks)
      parallelRun(blocks->count, [&](int t, int T) {
        for (int u = t; u < blocks->count; u += T) {
          const auto t0 = std::chrono::steady_clock::now();
          sphereSecondHalf(w, dt, asleep, blocks->grain[u], blocks->grain[u + 1]);
          if (blocks->busy_s)
            blocks->busy_s[u] += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        }
      });
    else
      parallelRun(loopThreads(threads, n), [&](int t, int T) {
        const auto [lo, hi] = blockOf(n, t, T);
        sphereSecondHalf(w, dt, asleep, lo, hi);
      });
    return;
  }
  parallelFor(threads, n, [&](long i) {
    if (asleep && asleep[i]) return;
    w.v[i] += h * w.inv_mass[i] * w.force[i];
    w.L[i] += h * w.torque[i];
  });
  refreshOmega(w, threads);
}

}  // namespace runout::engine

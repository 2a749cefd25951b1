// Segment distances of engine/src/narrow/distance.h. closestSegmentSegment gives near-parallel edges the
// middle of their overlap (aligned edges push through the centre of the shared part), which is not the
// closest pair: the Verlet lists' d0 must come from segmentDistanceLowerBound instead, a true lower bound of
// the segment distance, or the d0 skip drops edge pairs that are touching (docs/engine.md 3).
#include <gtest/gtest.h>

#include <cmath>

#include "narrow/distance.h"

namespace runout::engine {
namespace {

/// The segment distance by brute force: a dense grid of parameter pairs (an upper bound of the true
/// distance, within (length / samples) of it) [m].
double sampledDistance(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
  constexpr int kN = 2000;
  double best = 1e300;
  for (int i = 0; i <= kN; ++i) {
    const Vec3 x = p0 + (p1 - p0) * (static_cast<double>(i) / kN);
    best = std::min(best, (x - closestPointSegment(x, q0, q1)).norm());
  }
  for (int j = 0; j <= kN; ++j) {
    const Vec3 y = q0 + (q1 - q0) * (static_cast<double>(j) / kN);
    best = std::min(best, (y - closestPointSegment(y, p0, p1)).norm());
  }
  return best;
}

double bound(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
  Vec3 ca, cb;
  closestSegmentSegment(p0, p1, q0, q1, ca, cb);
  return segmentDistanceLowerBound(p0, p1, q0, q1, ca, cb);
}

// Two 1 mm edges 0.2 mm apart, the second tilted in the plane of the gap by less than the parallel
// threshold (1e-5 rad): the middle-of-overlap pair is about 0.5 mm x angle farther apart than the ends.
TEST(SegmentDistance, NearParallelMiddleOfOverlapIsNotTheClosestPairTheBoundIs) {
  const double gap = 2e-4, half = 5e-4, angle = 0.9e-5;
  const Vec3 p0(0, -half, 0), p1(0, half, 0);
  const Vec3 q0(gap - half * angle, -half, 0), q1(gap + half * angle, half, 0);
  Vec3 ca, cb;
  closestSegmentSegment(p0, p1, q0, q1, ca, cb);
  const double mid = (cb - ca).norm();
  const double truth = sampledDistance(p0, p1, q0, q1);
  std::printf("[measured] middle-of-overlap %.12e m, sampled %.12e m, bound %.12e m\n", mid, truth,
              bound(p0, p1, q0, q1));
  // The case the lists got wrong: the pair the contact loop measures is ~4.5e-9 m farther than the ends.
  EXPECT_GT(mid - truth, 4e-9);
  EXPECT_LE(bound(p0, p1, q0, q1), truth);
  EXPECT_GT(bound(p0, p1, q0, q1), truth - 1e-12);  // and tight: the end points are the closest pair
  // The contact loop's distance is never below the bound (the d0 skip compares the two).
  EXPECT_GE(mid, bound(p0, p1, q0, q1));
}

// Random near-parallel and crossing segments: the bound never exceeds the sampled distance, and equals
// closestSegmentSegment's distance (same bits) away from the parallel branch.
TEST(SegmentDistance, BoundHoldsForNearParallelAndCrossingSegments) {
  unsigned state = 12345u;
  auto uni = [&] {  // LCG in [-1, 1): deterministic, no library dependence
    state = state * 1664525u + 1013904223u;
    return (state >> 8) * (2.0 / 16777216.0) - 1.0;
  };
  for (int trial = 0; trial < 400; ++trial) {
    const Vec3 p0(uni(), uni(), uni());
    const Vec3 dir = Vec3(uni(), uni(), uni()).normalized();
    const double len = 0.5 + 0.5 * std::abs(uni());
    const Vec3 p1 = p0 + len * dir;
    // Half the trials near-parallel (tilts up to 2e-5 rad, across the threshold), half at any angle.
    Vec3 qdir = dir;
    if (trial % 2 == 0) {
      qdir = (dir + 2e-5 * Vec3(uni(), uni(), uni())).normalized();
    } else {
      qdir = Vec3(uni(), uni(), uni()).normalized();
    }
    const Vec3 q0 = p0 + 0.3 * Vec3(uni(), uni(), uni()) + 0.2 * len * uni() * dir;
    const Vec3 q1 = q0 + (0.5 + 0.5 * std::abs(uni())) * qdir;
    const double truth = sampledDistance(p0, p1, q0, q1);
    const double lb = bound(p0, p1, q0, q1);
    EXPECT_LE(lb, truth + 1e-12) << "trial " << trial;
    EXPECT_GT(lb, truth - 2e-3) << "trial " << trial;  // within the sampling resolution (len / 2000)
    const Vec3 u = p1 - p0, v = q1 - q0;
    const double s2 = 1.0 - u.dot(v) * u.dot(v) / (u.squaredNorm() * v.squaredNorm());
    if (s2 > 2.0 * kParallelSin2) {
      Vec3 ca, cb;
      closestSegmentSegment(p0, p1, q0, q1, ca, cb);
      EXPECT_EQ(lb, (cb - ca).norm()) << "trial " << trial;
    }
  }
}

}  // namespace
}  // namespace runout::engine

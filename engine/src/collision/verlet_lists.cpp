// Broad phase and feature-pair Verlet lists (Solver::rebuildLists): a cell grid over grain centres
// gives grain pairs within bound_A + bound_B + skin; for polyhedra a slab test along the line of
// centres keeps only the features that can reach the other grain, and the exact feature distance
// keeps the pairs within r_A + r_B + skin. Histories move to the new lists by a sorted merge on
// (grain pair, feature key): no hashing.
#include <algorithm>
#include <cmath>

#include "engine/collision/feature_pair.h"
#include "engine/world/solver.h"

namespace runout::engine {
namespace {

constexpr int kLocalBits = 21;  // local feature index bits in a key (2M features per grain)

std::uint64_t featureKey(std::uint64_t type, int la, int lb) {
  return (type << (2 * kLocalBits)) | (static_cast<std::uint64_t>(la) << kLocalBits) |
         static_cast<std::uint64_t>(lb);
}

}  // namespace

void Solver::rebuildLists() {
  const int n = w_.size();
  const bool poly = w_.shape == GrainShape::kSpheroPolyhedron;
  const double skin = params_.skin_m;
  ++stats_.rebuilds;
  need_rebuild_ = false;
  x_ref_ = w_.x;
  q_ref_ = w_.q;
  dx_.assign(n, Vec3::Zero());
  rot_.assign(n, 0.0);
  if (n == 0) return;

  // Cell grid over centres, cell edge >= 2 * max bound + skin so every pair is in neighbouring cells.
  double bmax = 0.0;
  Vec3 lo = w_.x[0], hi = w_.x[0];
  for (int i = 0; i < n; ++i) {
    bmax = std::max(bmax, w_.bound_radius[i]);
    lo = lo.cwiseMin(w_.x[i]);
    hi = hi.cwiseMax(w_.x[i]);
  }
  double cell = 2.0 * bmax + skin;
  std::array<long, 3> dims{};
  for (;;) {
    long total = 1;
    for (int k = 0; k < 3; ++k) {
      dims[k] = static_cast<long>((hi[k] - lo[k]) / cell) + 1;
      total *= dims[k];
    }
    if (total <= 4L * n + 64) break;  // a sparse spread: coarsen rather than allocate empty cells
    cell *= 1.5;
  }
  const long ncell = dims[0] * dims[1] * dims[2];
  grain_cell_.resize(n);
  cell_start_.assign(ncell + 1, 0);
  auto cellOf = [&](const Vec3& p, int k) {
    return std::min<long>(dims[k] - 1, static_cast<long>((p[k] - lo[k]) / cell));
  };
  for (int i = 0; i < n; ++i) {
    const long c = (cellOf(w_.x[i], 2) * dims[1] + cellOf(w_.x[i], 1)) * dims[0] + cellOf(w_.x[i], 0);
    grain_cell_[i] = static_cast<int>(c);
    ++cell_start_[c + 1];
  }
  for (long c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_grain_.resize(n);
  {
    std::vector<int> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (int i = 0; i < n; ++i) cell_grain_[fill[grain_cell_[i]]++] = i;
  }

  std::vector<std::pair<int, int>> cand;
  cand.reserve(static_cast<size_t>(n) * 8);
  for (int i = 0; i < n; ++i) {
    const long c = grain_cell_[i];
    const long cx = c % dims[0], cy = (c / dims[0]) % dims[1], cz = c / (dims[0] * dims[1]);
    for (long dz = -1; dz <= 1; ++dz) {
      const long z = cz + dz;
      if (z < 0 || z >= dims[2]) continue;
      for (long dy = -1; dy <= 1; ++dy) {
        const long y = cy + dy;
        if (y < 0 || y >= dims[1]) continue;
        for (long dx = -1; dx <= 1; ++dx) {
          const long x = cx + dx;
          if (x < 0 || x >= dims[0]) continue;
          const long cc = (z * dims[1] + y) * dims[0] + x;
          for (int s = cell_start_[cc]; s < cell_start_[cc + 1]; ++s) {
            const int j = cell_grain_[s];
            if (j <= i) continue;
            const double reach = w_.bound_radius[i] + w_.bound_radius[j] + skin;
            if ((w_.x[j] - w_.x[i]).squaredNorm() < reach * reach) cand.emplace_back(i, j);
          }
        }
      }
    }
  }
  std::sort(cand.begin(), cand.end());

  std::vector<GrainPair> pairs;
  std::vector<FeaturePair> feats;
  pairs.reserve(cand.size());
  if (!poly) {
    for (const auto& [a, b] : cand)
      pairs.push_back({a, b, 0, 0, Vec3::Zero(), Vec3::Zero(), false, 0.0,
                       std::sqrt(w_.mass[a] * w_.mass[b] / (w_.mass[a] + w_.mass[b]))});
  } else {
    const ShapeTable& s = w_.shapes;
    const std::vector<Vec3>& vw = w_.vert_world;
    face_c_.resize(s.faceCount());
    for (int f = 0; f < s.faceCount(); ++f)
      face_c_[f] = w_.normal_world[f].dot(vw[s.face_vert[s.face_vert_begin[f]]]);
    for (const auto& [a, b] : cand) {
      const double r_sum = w_.radius[a] + w_.radius[b];
      const double reach = r_sum + skin;
      const double reach2 = reach * reach;
      const Vec3 u = (w_.x[b] - w_.x[a]).normalized();
      const int va0 = s.vert_begin[a], va1 = s.vert_begin[a + 1];
      const int vb0 = s.vert_begin[b], vb1 = s.vert_begin[b + 1];
      // Slab test along the line of centres: the distance of two sets is at least the gap of their
      // projections, so a feature of A entirely below min_B - reach cannot touch B.
      double max_a = -1e300, min_b = 1e300;
      proj_a_.resize(va1 - va0);
      proj_b_.resize(vb1 - vb0);
      for (int k = va0; k < va1; ++k) max_a = std::max(max_a, proj_a_[k - va0] = u.dot(vw[k] - w_.x[a]));
      for (int k = vb0; k < vb1; ++k) min_b = std::min(min_b, proj_b_[k - vb0] = u.dot(vw[k] - w_.x[a]));
      if (min_b - max_a >= reach) continue;
      // Cull by the other core dilated by `reach` as a sharp polyhedron (every face plane moved out by
      // reach): it contains core (+) ball(reach), so a feature outside it cannot come within reach.
      // Vertices by their face-plane distances, edges by clipping the segment (Cyrus-Beck).
      auto insideDilated = [&](const Vec3& p, int g) {
        for (int f = s.face_begin[g]; f < s.face_begin[g + 1]; ++f)
          if (w_.normal_world[f].dot(p) - face_c_[f] >= reach) return false;
        return true;
      };
      auto segmentMeetsDilated = [&](const Vec3& p0, const Vec3& p1, int g) {
        double t_lo = 0.0, t_hi = 1.0;
        const Vec3 dp = p1 - p0;
        for (int f = s.face_begin[g]; f < s.face_begin[g + 1]; ++f) {
          const double num = face_c_[f] + reach - w_.normal_world[f].dot(p0);
          const double den = w_.normal_world[f].dot(dp);
          if (den == 0.0) {
            if (num <= 0.0) return false;
          } else if (den > 0.0) {
            t_hi = std::min(t_hi, num / den);
          } else {
            t_lo = std::max(t_lo, num / den);
          }
          if (t_lo > t_hi) return false;
        }
        return true;
      };
      keep_a_.resize(va1 - va0);
      keep_b_.resize(vb1 - vb0);
      for (int k = va0; k < va1; ++k)
        keep_a_[k - va0] = proj_a_[k - va0] > min_b - reach && insideDilated(vw[k], b);
      for (int k = vb0; k < vb1; ++k)
        keep_b_[k - vb0] = proj_b_[k - vb0] < max_a + reach && insideDilated(vw[k], a);
      auto keptA = [&](int gv) { return keep_a_[gv - va0] != 0; };
      auto keptB = [&](int gv) { return keep_b_[gv - vb0] != 0; };
      edges_a_.clear();
      edges_b_.clear();
      for (int e = s.edge_begin[a]; e < s.edge_begin[a + 1]; ++e) {
        const auto& ed = s.edge[e];
        if (keptA(ed[0]) || keptA(ed[1]) || segmentMeetsDilated(vw[ed[0]], vw[ed[1]], b))
          edges_a_.push_back(e);
      }
      for (int e = s.edge_begin[b]; e < s.edge_begin[b + 1]; ++e) {
        const auto& ed = s.edge[e];
        if (keptB(ed[0]) || keptB(ed[1]) || segmentMeetsDilated(vw[ed[0]], vw[ed[1]], a))
          edges_b_.push_back(e);
      }
      const int begin = static_cast<int>(feats.size());
      const Vec3* nw = w_.normal_world.data();
      auto consider = [&](std::uint8_t type, int fa, int fb, int la, int lb) {
        Vec3 ca, cb;
        if (!featureClosestPoints(s, vw.data(), nw, type, fa, fb, reach, ca, cb)) return;
        const double d2 = (cb - ca).squaredNorm();
        if (d2 < reach2) feats.push_back({featureKey(type, la, lb), fa, fb, Vec3::Zero(), std::sqrt(d2)});
      };
      for (int ea : edges_a_)
        for (int eb : edges_b_) consider(kEdgeEdge, ea, eb, ea - s.edge_begin[a], eb - s.edge_begin[b]);
      for (int fb = s.face_begin[b]; fb < s.face_begin[b + 1]; ++fb)
        for (int k = va0; k < va1; ++k)
          if (keptA(k)) consider(kVertexFace, k, fb, k - va0, fb - s.face_begin[b]);
      for (int fa = s.face_begin[a]; fa < s.face_begin[a + 1]; ++fa)
        for (int k = vb0; k < vb1; ++k)
          if (keptB(k)) consider(kFaceVertex, fa, k, fa - s.face_begin[a], k - vb0);
      const int end = static_cast<int>(feats.size());
      if (end == begin) continue;
      // Keys come out grouped by type but not sorted within VF/FV (outer loop on faces): sort the range.
      std::sort(feats.begin() + begin, feats.end(),
                [](const FeaturePair& x, const FeaturePair& y) { return x.key < y.key; });
      double d0_min = 1e300;
      for (int f = begin; f < end; ++f) d0_min = std::min(d0_min, feats[f].d0);
      pairs.push_back({a, b, begin, end, Vec3::Zero(), Vec3::Zero(), false, d0_min,
                       std::sqrt(w_.mass[a] * w_.mass[b] / (w_.mass[a] + w_.mass[b]))});
    }
  }

  // Move histories from the old lists: both are sorted by (a, b) and, within a pair, by key.
  std::vector<std::uint8_t> touch(feats.size(), 0);
  size_t op = 0;
  for (GrainPair& p : pairs) {
    while (op < pairs_.size() && (pairs_[op].a < p.a || (pairs_[op].a == p.a && pairs_[op].b < p.b))) ++op;
    if (op >= pairs_.size() || pairs_[op].a != p.a || pairs_[op].b != p.b) continue;
    const GrainPair& o = pairs_[op];
    p.xi = o.xi;
    p.roll = o.roll;
    p.touching = o.touching;
    int of = o.begin;
    for (int f = p.begin; f < p.end && of < o.end; ++f) {
      while (of < o.end && features_[of].key < feats[f].key) ++of;
      if (of < o.end && features_[of].key == feats[f].key) {
        feats[f].xi = features_[of].xi;
        touch[f] = feat_touch_[of];
      }
    }
  }
  pairs_.swap(pairs);
  features_.swap(feats);
  feat_touch_.swap(touch);
  feat_d0_.resize(features_.size());
  feat_ref_.resize(features_.size());
  feat_type_.resize(features_.size());
  for (size_t f = 0; f < features_.size(); ++f) {
    feat_ref_[f] = {features_[f].fa, features_[f].fb};
    feat_type_[f] = static_cast<std::uint8_t>(features_[f].key >> (2 * kLocalBits));
    float d = static_cast<float>(features_[f].d0);
    if (static_cast<double>(d) > features_[f].d0) d = std::nextafter(d, 0.0f);  // conservative: round down
    feat_d0_[f] = d;
  }
  stats_.grain_pairs = static_cast<std::int64_t>(pairs_.size());
  stats_.feature_pairs = static_cast<std::int64_t>(features_.size());
}

}  // namespace runout::engine

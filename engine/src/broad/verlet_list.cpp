#include "broad/verlet_list.h"

#include <algorithm>
#include <cmath>

#include "base/parallel.h"
#include "base/release.h"
#include "narrow/distance.h"
#include "narrow/feature_key.h"
#include "narrow/feature_pair.h"

namespace runout::engine {

void VerletList::init(const World& w) {
  const int n = w.size();
  reach_.assign(n, 0.0);
  if (w.shape != GrainShape::kSpheroPolyhedron) return;
  const ShapeTable& s = w.shapes;
  for (int i = 0; i < n; ++i)
    for (int k = s.vert_begin[i]; k < s.vert_begin[i + 1]; ++k)
      reach_[i] = std::max(reach_[i], s.vert_body[k].norm());
}

bool VerletList::needsRebuild(const World& w, double skin, int threads) {
  // Largest displacement of any core vertex since the last rebuild is at most |dx| + 2 reach |q - q0|
  // (chord of the rotation; see docs/engine.md). Rebuild once it could exceed half the skin.
  const double half = 0.5 * skin;
  const int n = w.size();
  // One flag per thread block, OR-ed after: no shared write.
  const int nt = loopThreads(threads, n);
  flags_.assign(nt, 0);
  if (w.shape == GrainShape::kSphere) {
    const double half2 = half * half;
    parallelRun(nt, [&](int t, int T) {
      const auto [lo, hi] = blockOf(n, t, T);
      for (long i = lo; i < hi; ++i)
        if ((w.x[i] - x_ref_[i]).squaredNorm() > half2) {
          flags_[t] = 1;
          break;
        }
    });
  } else {
    dx_.resize(n);
    rot_.resize(n);
    parallelRun(nt, [&](int t, int T) {
      const auto [lo, hi] = blockOf(n, t, T);
      for (long i = lo; i < hi; ++i) {
        dx_[i] = w.x[i] - x_ref_[i];
        const Quat& a = w.q[i];
        const Quat& b = q_ref_[i];
        const double sign = a.dot(b) < 0.0 ? -1.0 : 1.0;
        const double dq2 = (a.coeffs() - sign * b.coeffs()).squaredNorm();
        rot_[i] = 2.0 * reach_[i] * std::sqrt(dq2);
        if (dx_[i].norm() + rot_[i] > half) flags_[t] = 1;
      }
    });
  }
  for (char f : flags_)
    if (f) return true;
  return false;
}

void VerletList::polyFeatures(const World& w, double skin, double margin, double rot_margin, int a, int b,
                              Scratch& sc) const {
  const ShapeTable& s = w.shapes;
  const std::vector<Vec3>& vw = w.vert_world;
  const double r_sum = w.radius[a] + w.radius[b];
  const double reach = r_sum + skin + margin;
  const double reach2 = reach * reach;
  const Vec3 u = (w.x[b] - w.x[a]).normalized();
  const int va0 = s.vert_begin[a], va1 = s.vert_begin[a + 1];
  const int vb0 = s.vert_begin[b], vb1 = s.vert_begin[b + 1];
  // Slab test along the line of centres: the distance of two sets is at least the gap of their
  // projections, so a feature of A entirely below min_B - reach cannot touch B.
  double max_a = -1e300, min_b = 1e300;
  sc.proj_a.resize(va1 - va0);
  sc.proj_b.resize(vb1 - vb0);
  for (int k = va0; k < va1; ++k) max_a = std::max(max_a, sc.proj_a[k - va0] = u.dot(vw[k] - w.x[a]));
  for (int k = vb0; k < vb1; ++k) min_b = std::min(min_b, sc.proj_b[k - vb0] = u.dot(vw[k] - w.x[a]));
  if (min_b - max_a >= reach) return;
  // Cull by the other core dilated by `reach` as a sharp polyhedron (every face plane moved out by
  // reach): it contains core (+) ball(reach), so a feature outside it cannot come within reach.
  // Vertices by their face-plane distances, edges by clipping the segment (Cyrus-Beck).
  auto insideDilated = [&](const Vec3& p, int g) {
    for (int f = s.face_begin[g]; f < s.face_begin[g + 1]; ++f)
      if (nw_[f].dot(p) - face_c_[f] >= reach) return false;
    return true;
  };
  auto segmentMeetsDilated = [&](const Vec3& p0, const Vec3& p1, int g) {
    double t_lo = 0.0, t_hi = 1.0;
    const Vec3 dp = p1 - p0;
    for (int f = s.face_begin[g]; f < s.face_begin[g + 1]; ++f) {
      const double num = face_c_[f] + reach - nw_[f].dot(p0);
      const double den = nw_[f].dot(dp);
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
  sc.keep_a.resize(va1 - va0);
  sc.keep_b.resize(vb1 - vb0);
  for (int k = va0; k < va1; ++k)
    sc.keep_a[k - va0] = sc.proj_a[k - va0] > min_b - reach && insideDilated(vw[k], b);
  for (int k = vb0; k < vb1; ++k)
    sc.keep_b[k - vb0] = sc.proj_b[k - vb0] < max_a + reach && insideDilated(vw[k], a);
  auto keptA = [&](int gv) { return sc.keep_a[gv - va0] != 0; };
  auto keptB = [&](int gv) { return sc.keep_b[gv - vb0] != 0; };
  sc.edges_a.clear();
  sc.edges_b.clear();
  for (int e = s.edge_begin[a]; e < s.edge_begin[a + 1]; ++e) {
    const auto& ed = s.edge[e];
    if (keptA(ed[0]) || keptA(ed[1]) || segmentMeetsDilated(vw[ed[0]], vw[ed[1]], b)) sc.edges_a.push_back(e);
  }
  for (int e = s.edge_begin[b]; e < s.edge_begin[b + 1]; ++e) {
    const auto& ed = s.edge[e];
    if (keptB(ed[0]) || keptB(ed[1]) || segmentMeetsDilated(vw[ed[0]], vw[ed[1]], a)) sc.edges_b.push_back(e);
  }
  std::vector<ListedFeature>& feats = sc.features;
  const int begin = static_cast<int>(feats.size());
  const Vec3* nw = w.normal_world.data();
  auto consider = [&](std::uint8_t type, int fa, int fb, int la, int lb) {
    Vec3 ca, cb;
    if (!featureClosestPoints(s, vw.data(), nw, type, fa, fb, reach, ca, cb)) return;
    const double d2 = (cb - ca).squaredNorm();
    if (type == kEdgeEdge) {
      // d0 must bound from below every distance the contact loop will evaluate for this pair; for
      // near-parallel edges the pair above is not the closest one (narrow/distance.h).
      const auto& ea = s.edge[fa];
      const auto& eb = s.edge[fb];
      const double d = segmentDistanceLowerBound(vw[ea[0]], vw[ea[1]], vw[eb[0]], vw[eb[1]], ca, cb);
      if (d < reach) feats.push_back({featureKey(type, la, lb), fa, fb, d - rot_margin});
      return;
    }
    if (d2 < reach2) feats.push_back({featureKey(type, la, lb), fa, fb, std::sqrt(d2) - rot_margin});
  };
  for (int ea : sc.edges_a)
    for (int eb : sc.edges_b) consider(kEdgeEdge, ea, eb, ea - s.edge_begin[a], eb - s.edge_begin[b]);
  for (int fb = s.face_begin[b]; fb < s.face_begin[b + 1]; ++fb)
    for (int k = va0; k < va1; ++k)
      if (keptA(k)) consider(kVertexFace, k, fb, k - va0, fb - s.face_begin[b]);
  for (int fa = s.face_begin[a]; fa < s.face_begin[a + 1]; ++fa)
    for (int k = vb0; k < vb1; ++k)
      if (keptB(k)) consider(kFaceVertex, fa, k, fa - s.face_begin[a], k - vb0);
  const int end = static_cast<int>(feats.size());
  if (end == begin) return;
  // Keys come out grouped by type but not sorted within VF/FV (outer loop on faces): sort the range.
  std::sort(feats.begin() + begin, feats.end(),
            [](const ListedFeature& x, const ListedFeature& y) { return x.key < y.key; });
  double d0_min = 1e300;
  for (int f = begin; f < end; ++f) d0_min = std::min(d0_min, feats[f].d0);
  sc.pairs.push_back({a, b, begin, end, d0_min});
}

void VerletList::polyPair(const World& w, double skin, double margin, double rot_margin, int a, int b,
                          Scratch& sc) const {
  // Separation along each face normal of either core (a separating-axis lower bound on the core distance:
  // A lies behind its face plane f, so B's vertices all at least s in front of it put B at least s from
  // A). The largest one is d0_min; a pair separated by the reach or more cannot touch before the rebuild.
  // `margin` as in polyFeatures: the pair is kept while the present bound is below reach + margin, and its
  // d0_min is the bound less the rotational margin (the translational one is the pair's dx0).
  const ShapeTable& s = w.shapes;
  const Vec3* vw = w.vert_world.data();
  const Vec3* nw = nw_;
  const double reach = pairs_reach_factor_ * (w.radius[a] + w.radius[b]) + skin;
  double best = -1e300;
  auto sweep = [&](int f_owner, int v_owner) {
    const int v0 = s.vert_begin[v_owner], v1 = s.vert_begin[v_owner + 1];
    for (int f = s.face_begin[f_owner]; f < s.face_begin[f_owner + 1]; ++f) {
      double lo = 1e300;
      for (int k = v0; k < v1 && lo > best; ++k) lo = std::min(lo, nw[f].dot(vw[k]) - face_c_[f]);
      best = std::max(best, lo);
    }
  };
  sweep(a, b);
  if (best >= reach + margin) return;
  sweep(b, a);
  if (best >= reach + margin) return;
  sc.pairs.push_back({a, b, 0, 0, std::max(0.0, best) - rot_margin});
}

void VerletList::candidateFeatures(const World& w, double skin, int threads,
                                   const std::vector<char>* relisted, std::vector<ListedPair>& pairs,
                                   std::vector<ListedFeature>& feats, std::vector<Vec3>& dx0) {
  pairs.clear();
  feats.clear();
  dx0.clear();
  const ShapeTable& s = w.shapes;
  face_c_.resize(s.faceCount());
  const int nf = s.faceCount();
  nw_ = w.normal_world.data();
  if (!w.keep_normal_world) {  // posed for the culls (updateGrainGeometry's expression), freed after them
    face_n_.resize(nf);
    parallelFor(threads, w.size(), [&](long g) {
      const Mat3& r = w.rot[g];
      for (int f = s.face_begin[g]; f < s.face_begin[g + 1]; ++f) face_n_[f] = r * s.face_normal_body[f];
    });
    nw_ = face_n_.data();
  }
  parallelFor(threads, nf,
              [&](long f) { face_c_[f] = nw_[f].dot(w.vert_world[s.face_vert[s.face_vert_begin[f]]]); });
  // How far a grain's present core may lie from its reference one: 0 for a grain re-listed now.
  auto kept = [&](int g) { return relisted && !(*relisted)[g]; };
  auto margin = [&](int g) { return kept(g) ? dx_[g].norm() + rot_[g] : 0.0; };
  auto rotMargin = [&](int g) { return kept(g) ? rot_[g] : 0.0; };
  // A pair's dx0 (pairDx0): its grains' dx now, a re-listed grain's being reset to zero. Rejected: d0 less
  // the whole margin with no dx0 (what this replaced). The skip test then counts a kept grain's motion
  // twice, once in d0 and again in |dx_a - dx_b| as the column falls as a block: 3x the feature pairs
  // evaluated during the example column's collapse, 2.5x its wall time (docs/engine.md 3).
  auto dxNow = [&](int g) { return kept(g) ? dx_[g] : Vec3::Zero().eval(); };
  // Candidates in contiguous blocks, one per thread, each into its own lists; the blocks are joined in
  // order, so the lists are the serial ones whatever the thread count.
  const long nc = static_cast<long>(cand_.size());
  const int nt = loopThreads(threads, nc);
  scratch_.resize(nt);
  parallelRun(nt, [&](int t, int T) {
    Scratch& sc = scratch_[t];
    sc.pairs.clear();
    sc.features.clear();
    sc.pair_dx0.clear();
    const auto [lo, hi] = blockOf(nc, t, T);
    for (long c = lo; c < hi; ++c) {
      const int a = cand_[c].first, b = cand_[c].second;
      const double mg = relisted ? margin(a) + margin(b) : 0.0;
      const double rmg = relisted ? rotMargin(a) + rotMargin(b) : 0.0;
      const std::size_t before = sc.pairs.size();
      if (pairs_only_)
        polyPair(w, skin, mg, rmg, a, b, sc);
      else
        polyFeatures(w, skin, mg, rmg, a, b, sc);
      if (sc.pairs.size() != before)
        sc.pair_dx0.push_back(relisted ? (dxNow(a) - dxNow(b)).eval() : Vec3::Zero().eval());
    }
  });
  std::size_t np = 0, nfeat = 0;
  for (const Scratch& sc : scratch_) {
    np += sc.pairs.size();
    nfeat += sc.features.size();
  }
  pairs.reserve(np);
  feats.reserve(nfeat);
  dx0.reserve(np);
  for (Scratch& sc : scratch_) {
    const int offset = static_cast<int>(feats.size());
    for (ListedPair p : sc.pairs) {
      p.begin += offset;
      p.end += offset;
      pairs.push_back(p);
    }
    feats.insert(feats.end(), sc.features.begin(), sc.features.end());
    dx0.insert(dx0.end(), sc.pair_dx0.begin(), sc.pair_dx0.end());
    release(sc.pairs);  // the rebuild's scratch: not held between rebuilds (base/release.h)
    release(sc.features);
    release(sc.pair_dx0);
  }
  release(face_c_);  // read only by the culls above (8 B a face, ~110 B a Voronoi grain)
  release(face_n_);
  nw_ = nullptr;
}

void VerletList::rebuild(const World& w, double skin, int threads) {
  const int n = w.size();
  x_ref_ = w.x;
  if (w.shape == GrainShape::kSpheroPolyhedron) {
    q_ref_ = w.q;
    dx_.assign(n, Vec3::Zero());
    rot_.assign(n, 0.0);
  }  // spheres: the trigger and the ball test need x_ref only
  pairs_.clear();
  features_.clear();
  pair_dx0_.clear();
  if (n == 0) return;
  grid_.build(w, x_ref_, skin);
  grid_.allPairs(w, x_ref_, threads, cand_);
  if (w.shape != GrainShape::kSpheroPolyhedron) {
    pairs_.reserve(cand_.size());
    for (const auto& [a, b] : cand_) pairs_.push_back({a, b, 0, 0, 0.0});
  } else {
    candidateFeatures(w, skin, threads, nullptr, pairs_, features_, pair_dx0_);
  }
  release(cand_);
}

int VerletList::rebuildMoved(const World& w, double skin, int threads) {
  const int n = w.size();
  // The set to re-list: every grain that moved past a fraction of the skin (those past half are among
  // them). Spheres: a quarter (a sphere pair costs the same wherever its grains lie within the skin).
  // Polyhedra: a sixteenth. A kept grain's motion widens the d0 skip window of its kept pairs, so kept
  // grains must be nearly still. Rejected: a quarter, as for spheres: while the column moves as a whole
  // the example column then evaluated 105,509 feature pairs a step (116,192 before pairDx0) against
  // 37,348 with every grain re-listed at each trigger and 41,059 at a sixteenth (runout_bench, 6000
  // released steps); its run to rest took 599 s through the quick start, against 465 s with full
  // rebuilds and 397 s at a sixteenth (runout run, load 2-5; docs/engine.md 3).
  relist_.clear();
  relist_flag_.assign(n, 0);
  const bool sphere = w.shape != GrainShape::kSpheroPolyhedron;
  const double threshold = (sphere ? 0.25 : 0.0625) * skin;
  for (int i = 0; i < n; ++i) {
    const bool far = sphere ? (w.x[i] - x_ref_[i]).squaredNorm() > threshold * threshold
                            : dx_[i].norm() + rot_[i] > threshold;
    if (far) {
      relist_.push_back(i);
      relist_flag_[i] = 1;
    }
  }
  if (4 * relist_.size() > static_cast<std::size_t>(n)) {
    rebuild(w, skin, threads);
    return n;
  }
  for (int i : relist_) x_ref_[i] = w.x[i];
  if (!sphere)
    for (int i : relist_) q_ref_[i] = w.q[i];
  grid_.build(w, x_ref_, skin);
  grid_.pairsOf(w, x_ref_, relist_, relist_flag_, threads, cand_);
  new_pairs_.clear();
  new_features_.clear();
  std::vector<ListedPair>& fresh = scratch_pairs_;
  std::vector<ListedFeature>& fresh_feat = scratch_features_;
  std::vector<Vec3>& fresh_dx0 = scratch_dx0_;
  if (sphere) {
    fresh.clear();
    for (const auto& [a, b] : cand_) fresh.push_back({a, b, 0, 0, 0.0});
  } else {
    candidateFeatures(w, skin, threads, &relist_flag_, fresh, fresh_feat, fresh_dx0);
  }
  if (!sphere)
    for (int i : relist_) {
      dx_[i].setZero();
      rot_[i] = 0.0;
    }
  // Merge the kept pairs (neither grain re-listed; their references and features are unchanged) with the
  // fresh ones, both sorted by (a, b); polyhedra carry each pair's dx0 along.
  new_pairs_.reserve(pairs_.size());
  new_features_.reserve(features_.size());
  new_pair_dx0_.clear();
  if (!sphere) new_pair_dx0_.reserve(pair_dx0_.size());
  auto copy = [&](const ListedPair& p, const std::vector<ListedFeature>& from, const std::vector<Vec3>& dx0,
                  std::size_t i) {
    ListedPair q = p;
    q.begin = static_cast<int>(new_features_.size());
    new_features_.insert(new_features_.end(), from.begin() + p.begin, from.begin() + p.end);
    q.end = static_cast<int>(new_features_.size());
    new_pairs_.push_back(q);
    if (!sphere) new_pair_dx0_.push_back(dx0[i]);
  };
  std::size_t k = 0;
  for (std::size_t i = 0; i < pairs_.size(); ++i) {
    const ListedPair& p = pairs_[i];
    if (relist_flag_[p.a] || relist_flag_[p.b]) continue;
    while (k < fresh.size() && (fresh[k].a < p.a || (fresh[k].a == p.a && fresh[k].b < p.b))) {
      copy(fresh[k], fresh_feat, fresh_dx0, k);
      ++k;
    }
    copy(p, features_, pair_dx0_, i);
  }
  for (; k < fresh.size(); ++k) copy(fresh[k], fresh_feat, fresh_dx0, k);
  pairs_.swap(new_pairs_);
  features_.swap(new_features_);
  pair_dx0_.swap(new_pair_dx0_);
  release(new_pairs_);
  release(new_features_);
  release(new_pair_dx0_);
  release(fresh);
  release(fresh_feat);
  release(fresh_dx0);
  release(cand_);
  return static_cast<int>(relist_.size());
}

void VerletList::memory(std::vector<MemoryItem>& out) const {
  addItem(out, "list.pairs", HeapBytes{}.add(pairs_, pair_dx0_));
  addItem(out, "list.features", HeapBytes{}.add(features_));
  addItem(out, "list.per_grain",
          HeapBytes{}.add(x_ref_, q_ref_, reach_, dx_, rot_, relist_, relist_flag_, flags_));
  addItem(out, "list.face_planes", HeapBytes{}.add(face_c_, face_n_));
  HeapBytes s;
  s.add(new_pairs_, new_features_, new_pair_dx0_, scratch_pairs_, scratch_features_, scratch_dx0_, cand_);
  s.add(scratch_);  // the vector of Scratch itself
  for (const Scratch& t : scratch_)
    s.add(t.proj_a, t.proj_b, t.keep_a, t.keep_b, t.edges_a, t.edges_b, t.pairs, t.features, t.pair_dx0);
  addItem(out, "list.scratch", s);
  HeapBytes g;
  grid_.heap(g);
  addItem(out, "list.cell_grid", g);
}

}  // namespace runout::engine

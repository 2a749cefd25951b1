#include "contact/patch_contacts.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "base/release.h"
#include "engine/shape/polyhedron.h"

namespace runout::engine {

namespace {
/// The empty manifold, once: blendManifolds with it and a full-weight patch is the patch alone (a fresh
/// PatchManifold{} per call zeroed its four points every time).
const PatchManifold kNoManifold{};
}  // namespace

void blendManifolds(const PatchManifold& patch, const PatchManifold& features, BlendedManifold& out) {
  double beta = patch.kind == ManifoldKind::kFaceFace ? patchBlendWeight(patch.face_angle_rad) : 0.0;
  if (features.kind == ManifoldKind::kNone || features.count == 0) beta = patch.count > 0 ? 1.0 : 0.0;
  if (patch.kind == ManifoldKind::kNone || patch.count == 0) beta = 0.0;
  // The header fields only: the points past `count` are not read (no zeroing of 8 points per pair).
  out.count = 0;
  out.normal = Vec3::UnitZ();
  out.centroid = Vec3::Zero();
  out.kind = ManifoldKind::kNone;
  Vec3 nsum = Vec3::Zero(), csum = Vec3::Zero();
  auto add = [&](const PatchManifold& m, double share) {
    if (share <= 0.0) return;
    for (int i = 0; i < m.count; ++i) {
      ManifoldPoint p = m.points[i];
      p.weight *= share;
      p.tension *= share;
      if (!(p.weight > 0.0)) continue;  // a feature contact at zero overlap carries nothing
      csum += p.weight * p.point;
      out.points[out.count++] = p;
    }
    nsum += share * m.normal;
  };
  add(patch, beta);
  add(features, 1.0 - beta);
  if (out.count == 0) return;
  double wsum = 0.0;
  for (int i = 0; i < out.count; ++i) wsum += out.points[i].weight;
  // The weights sum to one by construction; dividing keeps the centroid exact after the zero-weight drops.
  out.centroid = csum / wsum;
  out.normal = nsum.norm() > 0.0 ? Vec3(nsum.normalized()) : out.points[0].normal;
  out.kind = beta >= 0.5 ? ManifoldKind::kFaceFace : ManifoldKind::kFeatures;
}

void pairManifold(const PosedCore& a, const PosedCore& b, BlendedManifold& out, FaceCache* cache) {
  if (cache && cache->sep_side >= 0) {
    // Most listed pairs of a packing do not touch and stay apart along the plane that separated them last
    // step: one dot product per vertex of the other core instead of the outcodes of both.
    if (separatedByPlane(a, b, cache->sep())) {
      out.count = 0;
      out.kind = ManifoldKind::kNone;
      return;
    }
    cache->setSep(SeparatingPlane{});
  }
  if (cache && cache->fa >= 0) {
    PatchManifold m;
    if (fullWeightFacePatchOf(a, cache->fa, b, cache->fb, m)) {
      blendManifolds(m, kNoManifold, out);
      return;
    }
  }
  SeparatingPlane sep;
  PatchManifold features;  // set only for a patch in the blend zone
  const PatchManifold m = computePatchManifold(a, b, nullptr, nullptr, &sep, &features);
  if (cache) {
    cache->fa = static_cast<std::int8_t>(m.kind == ManifoldKind::kFaceFace ? m.face_a : -1);
    cache->fb = static_cast<std::int8_t>(m.kind == ManifoldKind::kFaceFace ? m.face_b : -1);
    cache->setSep(sep);
  }
  if (m.kind == ManifoldKind::kFaceFace && patchBlendWeight(m.face_angle_rad) < 1.0) {
    blendManifolds(m, features, out);
    return;
  }
  blendManifolds(m, kNoManifold, out);
}

void wallManifold(const PosedCore& a, const Wall& wall, BlendedManifold& out) {
  const PatchShape& s = *a.shape;
  const int nv = static_cast<int>(s.vert.size());
  // Vertex contacts: for a convex core against a plane or the inside of a cylinder the nearest core point
  // is a vertex, so these are the exact contacts of the core's corners.
  std::array<PointContact, kPatchMaxVerts> pts;
  int n = 0;
  for (int v = 0; v < nv; ++v) {
    // surelyApart decides "gap >= r_s" without the tube's hypot wherever it can, and only where the
    // hypot would decide the same (wall.h): the same vertices are kept.
    if (wall.surelyApart(a.vert[v], a.r_s)) continue;
    const double gap = wall.gap(a.vert[v]);
    if (!(gap < a.r_s)) continue;
    PointContact& p = pts[n++];
    p.normal = wall.normal(a.vert[v]);
    p.overlap = a.r_s - gap;
    p.point = a.vert[v] + p.normal * (a.r_s - 0.5 * p.overlap);
  }
  if (n == 0) {
    out.count = 0;
    out.kind = ManifoldKind::kNone;
    return;
  }
  PatchManifold face;
  if (wall.shape == Wall::Shape::kPlaneZ0) {
    // Floor: gap(p) = p.z = 0 - n . p with n = -z (grain into wall). A face at full weight is the whole
    // manifold, so the vertex reduction is made only when the face patch does not cover it.
    if (facePlanePatch(a, Vec3(0, 0, -1), 0.0, face) && patchBlendWeight(face.face_angle_rad) >= 1.0) {
      blendManifolds(face, kNoManifold, out);
      return;
    }
  }
  blendManifolds(face, reducePointContacts(pts.data(), n, s.reach), out);
}

std::string PatchContacts::init(const World& w) {
  shapes_.clear();
  if (w.shape != GrainShape::kSpheroPolyhedron) return "";
  const ShapeTable& t = w.shapes;
  const int n = w.size();
  // The flat arrays first, sized once (the views below point into them); then each grain's shape from
  // makePatchShape, which checks the bounds and gives the face centres and radii, and whose vertices,
  // normals, edges and half lengths must be those of the table, bit for bit (the same core, the same
  // formulas in the same order: world_builder.cpp), since the views read the table's.
  face_vert_.resize(t.face_vert.size());
  face_radius_.resize(t.faceCount());
  edge_.resize(t.edgeCount());
  shapes_.resize(n);
  auto same = [](std::span<const double> a, const double* b) {
    return std::memcmp(a.data(), b, a.size_bytes()) == 0;
  };
  for (int i = 0; i < n; ++i) {
    ConvexPolyhedron core;
    const int v0 = t.vert_begin[i], f0 = t.face_begin[i], e0 = t.edge_begin[i];
    const int nv = t.vert_begin[i + 1] - v0, nf = t.face_begin[i + 1] - f0, ne = t.edge_begin[i + 1] - e0;
    core.vertices.assign(t.vert_body.begin() + v0, t.vert_body.begin() + v0 + nv);
    for (int f = f0; f < f0 + nf; ++f) {
      std::vector<int> ring;
      for (int k = t.face_vert_begin[f]; k < t.face_vert_begin[f + 1]; ++k)
        ring.push_back(t.face_vert[k] - v0);
      core.faces.push_back(std::move(ring));
    }
    const PatchShapeResult r = makePatchShape(core);
    std::string err = r.error;
    if (r.shape) {
      const PatchShapeData& d = *r.shape;
      bool ok =
          static_cast<int>(d.edge.size()) == ne &&
          same({d.face_normal.front().data(), 3 * d.face_normal.size()}, t.face_normal_body[f0].data()) &&
          same(d.edge_radius, t.edge_half_len.data() + e0);
      // The table's edges are absent while another solver under this law holds the world (it released
      // them after the same check on the same table, solver.cpp).
      const bool edges = static_cast<int>(t.edge.size()) == t.edgeCount();
      for (int e = 0; ok && edges && e < ne; ++e)
        ok = d.edge[e][0] + v0 == t.edge[e0 + e][0] && d.edge[e][1] + v0 == t.edge[e0 + e][1];
      const int k0 = t.face_vert_begin[f0];
      for (int f = 0; ok && f <= nf; ++f) ok = d.face_begin[f] + k0 == t.face_vert_begin[f0 + f];
      for (std::size_t k = 0; ok && k < d.face_vert.size(); ++k)
        ok = d.face_vert[k] + v0 == t.face_vert[k0 + k];
      if (!ok) err = "its patch shape differs from the world's shape table";
    }
    if (!err.empty()) {
      release(shapes_);
      return "grain " + std::to_string(i) + ": " + err + " (contact_model \"patch\")";
    }
    const PatchShapeData& d = *r.shape;
    const int k0 = t.face_vert_begin[f0];
    std::copy(d.face_vert.begin(), d.face_vert.end(), face_vert_.begin() + k0);
    std::copy(d.face_radius.begin(), d.face_radius.end(), face_radius_.begin() + f0);
    std::copy(d.edge.begin(), d.edge.end(), edge_.begin() + e0);
    PatchShape& s = shapes_[i];
    s.vert = {t.vert_body.data() + v0, static_cast<std::size_t>(nv)};
    s.face_begin = {t.face_vert_begin.data() + f0, static_cast<std::size_t>(nf + 1)};
    s.face_vert = face_vert_;  // whole: face_begin holds the table's offsets
    s.face_normal = {t.face_normal_body.data() + f0, static_cast<std::size_t>(nf)};
    s.face_radius = {face_radius_.data() + f0, static_cast<std::size_t>(nf)};
    s.edge = {edge_.data() + e0, static_cast<std::size_t>(ne)};
    s.edge_radius = {t.edge_half_len.data() + e0, static_cast<std::size_t>(ne)};
    s.reach = d.reach;
  }
  return "";
}

PosedCore PatchContacts::core(const World& w, int i) const {
  const ShapeTable& t = w.shapes;
  PosedCore c;
  c.shape = &shapes_[i];
  c.vert = w.vert_world.data() + t.vert_begin[i];
  // Under a Solver the world keeps no face normals (World::keep_normal_world) and never face centres: both
  // posed where read (PosedCore::faceNormal, faceCenter).
  c.face_normal = w.keep_normal_world ? w.normal_world.data() + t.face_begin[i] : nullptr;
  c.rot = &w.rot[i];
  c.center = w.x[i];
  c.r_s = w.radius[i];
  return c;
}

PatchContacts::PairResult PatchContacts::pair(const World& w, long k, PatchPair& p, const ContactMaterial& m,
                                              const ContactContext& ctx, double limit, PairForce& pf,
                                              PairEnergy* e) {
  PairResult res;
  const int a = p.a, b = p.b;
  BlendedManifold man;
  FaceCache& fc = face_cache[k];
  if (fc.a != a || fc.b != b) {  // the list was rebuilt: pair k is another
    fc = FaceCache{};
    fc.a = a;
    fc.b = b;
  }
  pairManifold(core(w, a), core(w, b), man, &fc);
  double& e_normal = pair_energy[k];
  e_normal = 0.0;
  if (man.count == 0) {
    if (p.touching) p.xi.setZero(), p.twist = 0.0, p.k_twist = 0.0, p.touching = false;
    return res;
  }
  const Body A{w.x[a], w.v[a], w.omega[a]};
  const Body B{w.x[b], w.v[b], w.omega[b]};
  const double r_a = w.radius[a];
  const double g_n = law::PatchPointLaw::dampingCoefficient(m, reducedMass(w, a, b), 1);
  const bool first = !p.touching;
  std::array<KernelResult, kBlendMaxPoints> kr;
  double fn_sum = 0.0;
  TwistArms arms;
  for (int j = 0; j < man.count; ++j) {
    const ManifoldPoint& mp = man.points[j];
    // The kernel places the point at base + n (r_a - overlap / 2); base is chosen so that is the
    // manifold's point.
    const ContactGap gap{mp.normal, mp.overlap, mp.point - mp.normal * (r_a - 0.5 * mp.overlap), mp.weight};
    Vec3 unused = Vec3::Zero();
    kr[j] = contactKernel<law::PatchPointLaw>(gap, A, &B, {m, g_n, ctx.dt, limit, r_a, first}, unused);
    if (!kr[j].ok) {
      res.ok = false;
      res.failed = gap;
      return res;
    }
    arms.add(man, j, kr[j].force.fn);
    addZeroLinePull(m, mp, kr[j]);
    fn_sum += kr[j].force.fn;
    e_normal += law::PatchPointLaw::normalEnergy(m, kr[j].g);
  }
  fn_sum = std::max(0.0, fn_sum);
  p.touching = true;
  res.touching = true;
  res.points = man.count;
  const Vec3 c = man.centroid;
  const Vec3 vrel = (w.v[b] + w.omega[b].cross(c - w.x[b])) - (w.v[a] + w.omega[a].cross(c - w.x[a]));
  const Vec3 vt = vrel - vrel.dot(man.normal) * man.normal;
  const Vec3 ft = law::patchTangential(m, man.normal, vt, fn_sum, ctx.dt, p.xi);
  const Vec3 twist_b = law::patchTwist(m, arms.j, arms.arm_fn, (w.omega[b] - w.omega[a]).dot(man.normal),
                                       ctx.dt, p.twist, p.k_twist) *
                       man.normal;  // on b; a gets -twist_b
  Vec3 fb_sum = Vec3::Zero(), ta_sum = -twist_b, tb_sum = twist_b;
  if (e) *e = PairEnergy{Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), -twist_b, twist_b};
  for (int j = 0; j < man.count; ++j) {
    KernelResult& r = kr[j];
    const Vec3 share = man.points[j].weight * ft;  // w_i F_t at x_i: F_t at the centroid, in sum
    r.force.ft = share;
    r.force.f += share;
    const Vec3& f = r.force.f;
    fb_sum += f;
    tb_sum += r.rb.cross(f);
    ta_sum -= r.ra.cross(f);
    if (e) {
      const Vec3 fd = (r.force.fn - r.force.fn_elastic) * r.g.n;
      e->fd_b += fd;
      e->td_b += r.rb.cross(fd);
      e->td_a -= r.ra.cross(fd);
      e->ft_b += share;
      e->tt_b += r.rb.cross(share);
      e->tt_a -= r.ra.cross(share);
    }
    if (ctx.capture) ctx.capture->push_back({a, b, r.g.point, -f, r.g.overlap});
  }
  pf.f_b = fb_sum;
  pf.t_a = ta_sum;
  pf.t_b = tb_sum;
  return res;
}

void PatchContacts::memory(std::vector<MemoryItem>& out) const {
  addItem(out, "patch.shapes", HeapBytes{}.add(shapes_, face_vert_, face_radius_, edge_));
  addItem(out, "patch.pair_caches", HeapBytes{}.add(face_cache, pair_energy));
  addItem(out, "patch.wall_energy", HeapBytes{}.add(wall_energy));
}

}  // namespace runout::engine

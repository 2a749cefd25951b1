// The patch manifold of two sphero-polyhedra (docs/patch-contacts.md). Hot path: fixed-size stack buffers
// only; the bounds are the kPatch* constants of patch.h, checked once per shape by makePatchShape.
#include "narrow/patch.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <map>
#include <utility>

#include "narrow/distance.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define RUNOUT_OUTCODES_AVX2 1
#endif

namespace runout::engine {

namespace {

using Vec2 = Eigen::Vector2d;

/// Cross product of 2-vectors (z of the 3D cross).
double cross2(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

/// A convex polygon in the patch plane (2D coordinates in the frame of a PatchFrame).
struct Polygon2 {
  int n = 0;
  std::array<Vec2, kPatchMaxPolygon> p;
};

/// Keeps the part of `in` where f(p) = c0 + g . p >= 0 (Sutherland-Hodgman against one half-plane). A vertex
/// with f exactly 0 is kept and no intersection is made next to it, so boundaries that coincide (aligned
/// faces) add no duplicate vertices. `out` must not alias `in`. A convex input gains at most one vertex; a
/// round-off-crumpled one could gain more, so the output stops at the buffer's capacity instead of
/// overrunning it (the polygon then loses a sliver, never memory). Returns false, leaving `out` untouched,
/// when no vertex is outside: the result is then `in` itself (the clip would copy it vertex for vertex), and
/// the caller keeps it instead of paying the copy. Most clips of a packing's patches are of that kind (one
/// face inside the other's edges, the overlap positive everywhere).
[[gnu::always_inline]] inline bool clipHalfPlane(const Polygon2& in, double c0, const Vec2& g,
                                                 Polygon2& out) {
  // Rejected (docs/patch-contacts.md 9, fourth sitting): f for two vertices per step in one register pair,
  // and a second pass gated on (f_prev < 0) != (f_cur < 0) with a branch-free keep. Bitwise the same and
  // 0.75 % fewer instructions in the packed column, but 2-3 % more CPU time in concurrent A/B runs
  // (cachegrind's branch model: 11-31 % more mispredicts in clipFacePair); this loop's branches are cheaper.
  std::array<double, kPatchMaxPolygon> f;
  bool outside = false;
  for (int k = 0; k < in.n; ++k) {
    f[k] = c0 + g.dot(in.p[k]);
    outside |= f[k] < 0.0;
  }
  if (!outside) return false;
  // The count in a local (a store through out.n after every vertex otherwise: the compiler cannot tell it
  // from the point stores). Each input vertex emits at most two (the crossing before it and itself), so
  // below half the capacity no emit needs the capacity test; the tested loop is the same arithmetic.
  int m = 0;
  double f_prev = f[in.n - 1];
  Vec2 prev = in.p[in.n - 1];
  if (2 * in.n <= kPatchMaxPolygon) {
    for (int k = 0; k < in.n; ++k) {
      const Vec2& cur = in.p[k];
      const double f_cur = f[k];
      if ((f_prev < 0.0 && f_cur > 0.0) || (f_prev > 0.0 && f_cur < 0.0)) {
        const double t = f_prev / (f_prev - f_cur);
        out.p[m++] = prev + t * (cur - prev);
      }
      if (f_cur >= 0.0) out.p[m++] = cur;
      prev = cur;
      f_prev = f_cur;
    }
    out.n = m;
    return true;
  }
  for (int k = 0; k < in.n; ++k) {
    const Vec2& cur = in.p[k];
    const double f_cur = f[k];
    if ((f_prev < 0.0 && f_cur > 0.0) || (f_prev > 0.0 && f_cur < 0.0)) {
      const double t = f_prev / (f_prev - f_cur);
      if (m < kPatchMaxPolygon) out.p[m++] = prev + t * (cur - prev);
    }
    if (f_cur >= 0.0 && m < kPatchMaxPolygon) out.p[m++] = cur;
    prev = cur;
    f_prev = f_cur;
  }
  out.n = m;
  return true;
}

/// Ping-pong pair of polygon buffers: clip() leaves the result in cur() and swaps only when the clip wrote.
/// The two as pointers (an index into buf made every clip multiply it by the buffer's size).
struct ClipBuffers {
  Polygon2 buf[2];
  Polygon2* in = &buf[0];
  Polygon2* out = &buf[1];
  ClipBuffers() = default;
  ClipBuffers(const ClipBuffers&) = delete;
  ClipBuffers& operator=(const ClipBuffers&) = delete;
  void reset() { in = &buf[0], out = &buf[1]; }
  Polygon2& cur() { return *in; }
  void clip(double c0, const Vec2& g) {
    if (in->n > 0 && clipHalfPlane(*in, c0, g, *out)) std::swap(in, out);
  }
};

/// Area, centroid and central second moments (per unit area) of a CCW polygon, by Green's theorem over its
/// edges (e.g. Bourke, "Calculating the area and centroid of a polygon", and the second-moment analogue).
/// Coordinates are shifted to the vertex mean first so the moments do not cancel.
struct AreaMoments {
  double area = 0.0;
  Vec2 centroid = Vec2::Zero();
  double sxx = 0.0, syy = 0.0, sxy = 0.0;  ///< central second moments / area [m^2]
};

AreaMoments areaMoments(const Polygon2& poly) {
  AreaMoments m;
  if (poly.n < 3) return m;
  Vec2 mean = Vec2::Zero();
  for (int k = 0; k < poly.n; ++k) mean += poly.p[k];
  mean /= poly.n;
  double a2 = 0.0, cx = 0.0, cy = 0.0, ixx = 0.0, iyy = 0.0, ixy = 0.0;
  for (int k = 0; k < poly.n; ++k) {
    const Vec2 p = poly.p[k] - mean;
    const Vec2 q = poly.p[k + 1 == poly.n ? 0 : k + 1] - mean;
    const double c = cross2(p, q);
    a2 += c;
    cx += (p.x() + q.x()) * c;
    cy += (p.y() + q.y()) * c;
    iyy += (p.x() * p.x() + p.x() * q.x() + q.x() * q.x()) * c;  // int x^2 dA times 12
    ixx += (p.y() * p.y() + p.y() * q.y() + q.y() * q.y()) * c;  // int y^2 dA times 12
    ixy += (p.x() * q.y() + 2.0 * p.x() * p.y() + 2.0 * q.x() * q.y() + q.x() * p.y()) * c;  // times 24
  }
  m.area = 0.5 * a2;
  if (!(m.area > 0.0)) return AreaMoments{};
  const Vec2 c(cx / (3.0 * a2), cy / (3.0 * a2));
  m.centroid = mean + c;
  m.sxx = iyy / (12.0 * m.area) - c.x() * c.x();
  m.syy = ixx / (12.0 * m.area) - c.y() * c.y();
  m.sxy = ixy / (24.0 * m.area) - c.x() * c.y();
  return m;
}

/// The plane of a face-face patch: origin, orthonormal in-plane axes u, w and normal n = u x w (A -> B).
/// Along n, at in-plane point p, the dilated surfaces of A and B lie at heights top_a(p) and bot_b(p), both
/// affine in p; overlap(p) = top_a - bot_b and the contact point is at their mean height.
struct PatchFrame {
  Vec3 o, u, w, n;
  double d0 = 0.0;  ///< overlap at p = 0 [m]
  Vec2 dg;          ///< gradient of the overlap in (u, w)
  double m0 = 0.0;  ///< mid height at p = 0 [m]
  Vec2 mg;          ///< gradient of the mid height
  double overlap(const Vec2& p) const { return d0 + dg.dot(p); }
  Vec3 point(const Vec2& p) const { return o + p.x() * u + p.y() * w + (m0 + mg.dot(p)) * n; }
};

/// One core's face planes as lanes (structure of arrays, padded to a multiple of four with zero normals and
/// centres), for outcodes() two or four faces at a time.
struct FaceLanes {
  int n = 0;  ///< faces (the padding lanes are past it)
  alignas(32) std::array<double, kPatchMaxFaces> nx, ny, nz, cx, cy, cz;
  void load(const PosedCore& c) {
    n = static_cast<int>(c.shape->face_normal.size());
    for (int f = 0; f < n; ++f) {
      const Vec3& nf = c.face_normal[f];
      const Vec3& cf = c.face_center[f];
      nx[f] = nf.x(), ny[f] = nf.y(), nz[f] = nf.z();
      cx[f] = cf.x(), cy[f] = cf.y(), cz[f] = cf.z();
    }
    for (int f = n; f % 4 != 0; ++f) nx[f] = ny[f] = nz[f] = cx[f] = cy[f] = cz[f] = 0.0;
  }
};

#if RUNOUT_OUTCODES_AVX2
/// outcodes() four faces per instruction, for a CPU with AVX2 (chosen at run time, kHasAvx2): the same
/// operations per lane in the same order (mul, add, sub; no FMA, which `target("avx2")` does not enable and
/// the intrinsics would not use), so the same bits as the SSE2 and scalar loops on every machine.
__attribute__((target("avx2"))) void outcodesAvx2(const Vec3* p, int np, const FaceLanes& lanes, double reach,
                                                  std::uint64_t live, std::uint64_t* code) {
  const int nf = lanes.n;
  const __m256d r = _mm256_set1_pd(reach);
  for (int v = 0; v < np; ++v) {
    const __m256d px = _mm256_set1_pd(p[v].x()), py = _mm256_set1_pd(p[v].y()), pz = _mm256_set1_pd(p[v].z());
    std::uint64_t c = 0;
    for (int f = 0; f < nf; f += 4) {
      const __m256d dx = _mm256_sub_pd(px, _mm256_load_pd(&lanes.cx[f]));
      const __m256d dy = _mm256_sub_pd(py, _mm256_load_pd(&lanes.cy[f]));
      const __m256d dz = _mm256_sub_pd(pz, _mm256_load_pd(&lanes.cz[f]));
      const __m256d d = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(_mm256_load_pd(&lanes.nx[f]), dx),
                                                    _mm256_mul_pd(_mm256_load_pd(&lanes.ny[f]), dy)),
                                      _mm256_mul_pd(_mm256_load_pd(&lanes.nz[f]), dz));
      c |= static_cast<std::uint64_t>(_mm256_movemask_pd(_mm256_cmp_pd(d, r, _CMP_GE_OQ))) << f;
    }
    code[v] = c & live;
  }
}
const bool kHasAvx2 = __builtin_cpu_supports("avx2");
#endif

/// Outcode of each of the np points p against the other core's face slabs (`lanes`): bit f set when the point
/// lies at least `reach` in front of face f's plane, n_f . (p - c_f) >= reach, so at least `reach` from the
/// whole core (a convex core lies behind every plane). Two points with a common bit bound a segment (or
/// polygon) that is wholly that far: the Cohen-Sutherland trick, sound for any convex core. With SSE2 two
/// faces per instruction (the scalar loop was one face at a time, `n_f.dot(p - c_f)`), each lane computing
/// ((n_x d_x + n_y d_y) + n_z d_z) >= reach with d = p - c, the order of Eigen's 3-vector dot in this build
/// (as the paired projections of the clip, section 9, fourth sitting), and no fused multiply-add
/// (-ffp-contract=off), so each lane rounds as that expression did; a NaN compares false in both. The padding
/// lanes' bits are masked off. With AVX2 (outcodesAvx2, chosen at run time) four faces at a time. The
/// outcodes are about 90 % of a full search's own instructions (about 840 point-face tests of two Voronoi
/// cores, 20 Ir each as scalar code: docs/patch-contacts.md 9, fifth sitting).
void outcodes(const Vec3* p, int np, const FaceLanes& lanes, double reach, std::uint64_t* code) {
  const int nf = lanes.n;
  const std::uint64_t live = nf >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << nf) - 1;
#if RUNOUT_OUTCODES_AVX2
  if (kHasAvx2) return outcodesAvx2(p, np, lanes, reach, live, code);
#endif
#if defined(__SSE2__)
  const __m128d r = _mm_set1_pd(reach);
  for (int v = 0; v < np; ++v) {
    const __m128d px = _mm_set1_pd(p[v].x()), py = _mm_set1_pd(p[v].y()), pz = _mm_set1_pd(p[v].z());
    std::uint64_t c = 0;
    for (int f = 0; f < nf; f += 2) {
      const __m128d dx = _mm_sub_pd(px, _mm_load_pd(&lanes.cx[f]));
      const __m128d dy = _mm_sub_pd(py, _mm_load_pd(&lanes.cy[f]));
      const __m128d dz = _mm_sub_pd(pz, _mm_load_pd(&lanes.cz[f]));
      const __m128d d = _mm_add_pd(
          _mm_add_pd(_mm_mul_pd(_mm_load_pd(&lanes.nx[f]), dx), _mm_mul_pd(_mm_load_pd(&lanes.ny[f]), dy)),
          _mm_mul_pd(_mm_load_pd(&lanes.nz[f]), dz));
      c |= static_cast<std::uint64_t>(_mm_movemask_pd(_mm_cmpge_pd(d, r))) << f;
    }
    code[v] = c & live;
  }
#else
  for (int v = 0; v < np; ++v) {
    std::uint64_t c = 0;
    for (int f = 0; f < nf; ++f) {
      const double d = (lanes.nx[f] * (p[v].x() - lanes.cx[f]) + lanes.ny[f] * (p[v].y() - lanes.cy[f])) +
                       lanes.nz[f] * (p[v].z() - lanes.cz[f]);
      if (d >= reach) c |= std::uint64_t{1} << f;
    }
    code[v] = c & live;
  }
#endif
}

/// The faces f of `lanes` whose plane the point p is within `reach` of: neither n_f . (p - c_f) >= reach nor
/// <= -reach, the two tests of gatherFeatures' vertex-face loop on the value outcodes() computes (the same
/// lanes, so the same bits; a NaN passes, as it passed those tests). That loop then visits only these
/// faces, in the same order, instead of evaluating every face of the other core per vertex.
#if RUNOUT_OUTCODES_AVX2
__attribute__((target("avx2"))) std::uint64_t nearFacesAvx2(const Vec3& p, const FaceLanes& lanes,
                                                            double reach) {
  const __m256d r = _mm256_set1_pd(reach), mr = _mm256_set1_pd(-reach);
  const __m256d px = _mm256_set1_pd(p.x()), py = _mm256_set1_pd(p.y()), pz = _mm256_set1_pd(p.z());
  std::uint64_t far = 0;
  for (int f = 0; f < lanes.n; f += 4) {
    const __m256d dx = _mm256_sub_pd(px, _mm256_load_pd(&lanes.cx[f]));
    const __m256d dy = _mm256_sub_pd(py, _mm256_load_pd(&lanes.cy[f]));
    const __m256d dz = _mm256_sub_pd(pz, _mm256_load_pd(&lanes.cz[f]));
    const __m256d d = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(_mm256_load_pd(&lanes.nx[f]), dx),
                                                  _mm256_mul_pd(_mm256_load_pd(&lanes.ny[f]), dy)),
                                    _mm256_mul_pd(_mm256_load_pd(&lanes.nz[f]), dz));
    const __m256d out = _mm256_or_pd(_mm256_cmp_pd(d, r, _CMP_GE_OQ), _mm256_cmp_pd(d, mr, _CMP_LE_OQ));
    far |= static_cast<std::uint64_t>(_mm256_movemask_pd(out)) << f;
  }
  return far;
}
#endif

std::uint64_t nearFaces(const Vec3& p, const FaceLanes& lanes, double reach) {
  const int nf = lanes.n;
  const std::uint64_t live = nf >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << nf) - 1;
#if RUNOUT_OUTCODES_AVX2
  if (kHasAvx2) return ~nearFacesAvx2(p, lanes, reach) & live;
#endif
  std::uint64_t far = 0;
#if defined(__SSE2__)
  const __m128d r = _mm_set1_pd(reach), mr = _mm_set1_pd(-reach);
  const __m128d px = _mm_set1_pd(p.x()), py = _mm_set1_pd(p.y()), pz = _mm_set1_pd(p.z());
  for (int f = 0; f < nf; f += 2) {
    const __m128d dx = _mm_sub_pd(px, _mm_load_pd(&lanes.cx[f]));
    const __m128d dy = _mm_sub_pd(py, _mm_load_pd(&lanes.cy[f]));
    const __m128d dz = _mm_sub_pd(pz, _mm_load_pd(&lanes.cz[f]));
    const __m128d d = _mm_add_pd(
        _mm_add_pd(_mm_mul_pd(_mm_load_pd(&lanes.nx[f]), dx), _mm_mul_pd(_mm_load_pd(&lanes.ny[f]), dy)),
        _mm_mul_pd(_mm_load_pd(&lanes.nz[f]), dz));
    far |= static_cast<std::uint64_t>(_mm_movemask_pd(_mm_or_pd(_mm_cmpge_pd(d, r), _mm_cmple_pd(d, mr))))
           << f;
  }
#else
  for (int f = 0; f < nf; ++f) {
    const double d = (lanes.nx[f] * (p.x() - lanes.cx[f]) + lanes.ny[f] * (p.y() - lanes.cy[f])) +
                     lanes.nz[f] * (p.z() - lanes.cz[f]);
    if (d >= reach || d <= -reach) far |= std::uint64_t{1} << f;
  }
#endif
  return ~far & live;
}

/// The per-call cull state of one grain pair: outcodes of each core's vertices against the other's slabs,
/// and their AND over each face and edge. Stack arrays of the kPatchMax* bounds.
struct CullCodes {
  std::array<std::uint64_t, kPatchMaxVerts> vert_a, vert_b;
  std::array<std::uint64_t, kPatchMaxFaces> face_a, face_b;
  FaceLanes lanes_a, lanes_b;  ///< each core's face planes, for the outcodes and gatherFeatures' nearFaces

  void compute(const PosedCore& a, const PosedCore& b, double reach) {
    const PatchShape& sa = *a.shape;
    const PatchShape& sb = *b.shape;
    lanes_b.load(b);
    outcodes(a.vert, static_cast<int>(sa.vert.size()), lanes_b, reach, vert_a.data());
    lanes_a.load(a);
    outcodes(b.vert, static_cast<int>(sb.vert.size()), lanes_a, reach, vert_b.data());
    faceCodes(sa, vert_a, face_a);
    faceCodes(sb, vert_b, face_b);
  }
  /// A face plane of one core with every vertex of the other at least `reach` in front of it (the AND of
  /// the other core's vertex outcodes is non-zero): the plane separates the cores by the reach, so nothing
  /// touches (the separating-axis test on face normals, free once the outcodes are known). Neighbouring
  /// Voronoi cells just apart (coincident faces a little more than 2 r_s apart) are rejected here instead
  /// of by the exact distances of every feature pair of the shared face.
  bool separated(const PatchShape& sa, const PatchShape& sb) const {
    return separatingFace(sa, sb).side >= 0;
  }
  /// The face of that test: the lowest face of A whose bit every vertex of B has, else of B, else none.
  SeparatingPlane separatingFace(const PatchShape& sa, const PatchShape& sb) const {
    std::uint64_t and_b = ~std::uint64_t{0}, and_a = ~std::uint64_t{0};
    for (std::size_t v = 0; v < sb.vert.size(); ++v) and_b &= vert_b[v];
    if (and_b != 0) return {0, std::countr_zero(and_b)};
    for (std::size_t v = 0; v < sa.vert.size(); ++v) and_a &= vert_a[v];
    if (and_a != 0) return {1, std::countr_zero(and_a)};
    return {};
  }
  static void faceCodes(const PatchShape& s, const std::array<std::uint64_t, kPatchMaxVerts>& vc,
                        std::array<std::uint64_t, kPatchMaxFaces>& fc) {
    for (std::size_t f = 0; f + 1 < s.face_begin.size(); ++f) {
      std::uint64_t c = ~std::uint64_t{0};
      for (int k = s.face_begin[f]; k < s.face_begin[f + 1]; ++k) c &= vc[s.face_vert[k]];
      fc[f] = c;
    }
  }
};

/// Clips face fa of A against face fb of B in the plane normal to their bisector; `extra` [m] widens both
/// sphero-radii by extra/2 (0 for the contact, the skin for counting). The result is the part of the
/// overlap of the projected faces where the dilated faces overlap, left in `clip.cur()`; frame set for it.
/// Returns the area.
double clipFacePair(const PosedCore& a, int fa, const PosedCore& b, int fb, double extra, ClipBuffers& clip,
                    PatchFrame& fr, AreaMoments& mom) {
  const PatchShape& sa = *a.shape;
  const PatchShape& sb = *b.shape;
  const Vec3 na = a.faceNormal(fa);
  const Vec3 nb = b.faceNormal(fb);
  fr.n = (na - nb).normalized();
  // Any in-plane basis: area, centroid and moments do not depend on it (nor do the manifold points, which
  // come from the principal axes).
  const Vec3 helper = std::abs(fr.n.x()) < 0.6 ? Vec3::UnitX() : Vec3::UnitY();
  fr.u = fr.n.cross(helper).normalized();
  fr.w = fr.n.cross(fr.u);
  const Vec3 ca = a.faceCenter(fa), cb = b.faceCenter(fb);
  fr.o = 0.5 * (ca + cb);
  const double cna = na.dot(fr.n);  // > 0
  const double cnb = nb.dot(fr.n);  // < 0
  const double ra = a.r_s + 0.5 * extra;
  const double rb = b.r_s + 0.5 * extra;
  // Height along n of A's face plane at o + p: na.(c_a - o - p.x u - p.y w) / cna; B's likewise.
  const double ha0 = na.dot(ca - fr.o) / cna;
  const double hb0 = nb.dot(cb - fr.o) / cnb;
  // (n.u, n.w) as one lane pair, the projection's arithmetic below: the same bits as the two dots.
  const Vec2 uw_x(fr.u.x(), fr.w.x()), uw_y(fr.u.y(), fr.w.y()), uw_z(fr.u.z(), fr.w.z());
  auto dotUW = [&](const Vec3& d) { return Vec2((d.x() * uw_x + d.y() * uw_y) + d.z() * uw_z); };
  const Vec2 hag = -dotUW(na) / cna;
  const Vec2 hbg = -dotUW(nb) / cnb;
  const double top0 = ha0 + ra / cna;  // A's dilated surface
  const double bot0 = hb0 + rb / cnb;  // B's dilated surface (cnb < 0: below B's face)
  fr.d0 = top0 - bot0;
  fr.dg = hag - hbg;
  fr.m0 = 0.5 * (top0 + bot0);
  fr.mg = 0.5 * (hag + hbg);

  // A's ring is CCW about na ~ n; B's is CCW about nb ~ -n, so it is reversed to be CCW about n.
  const int a0 = sa.face_begin[fa], na_v = sa.face_begin[fa + 1] - a0;
  const int b0 = sb.face_begin[fb], nb_v = sb.face_begin[fb + 1] - b0;
  // (d.u, d.w) of d = vertex - o as one pair: columns (u_i, w_i), each lane ((d_x u_x + d_y u_y) + d_z u_z),
  // the order of Eigen's 3-vector dot in this build, so the same bits as d.dot(u), d.dot(w) one at a time
  // (the Voronoi patch golden hash pins it) in half the multiplications' instructions.
  auto project = [&](const Vec3& v) { return dotUW(v - fr.o); };
  std::array<Vec2, kPatchMaxFaceVerts> ring_a;
  for (int k = 0; k < na_v; ++k) ring_a[k] = project(a.vert[sa.face_vert[a0 + k]]);
  clip.reset();
  Polygon2& ring_b = clip.cur();
  ring_b.n = nb_v;
  double r2_b = 0.0;  // largest |p|^2 on B's ring: the clipped polygon lies in that disc about o
  for (int k = 0; k < nb_v; ++k) {
    ring_b.p[k] = project(b.vert[sb.face_vert[b0 + nb_v - 1 - k]]);
    r2_b = std::max(r2_b, ring_b.p[k].squaredNorm());
  }
  for (int k = 0; k < na_v; ++k) {
    const Vec2& p = ring_a[k];
    const Vec2 e = ring_a[k + 1 == na_v ? 0 : k + 1] - p;
    // Inside = left of the edge: cross(e, x - p) = (-e.y, e.x) . x - cross(e, p) >= 0.
    clip.clip(-cross2(e, p), Vec2(-e.y(), e.x()));
  }
  // An affine f = c0 + g . p is at least c0 - |g| r_b on that disc. Where this bound exceeds the round-off
  // of f's terms by far (1e-9 of their size; f and the clipped vertices are good to a few ulp), no vertex
  // has f < 0, so the clip would keep the polygon as it is (clipHalfPlane returns false): its evaluation
  // per vertex is skipped, with the same result to the bit (in the packed example column: 0.9 % fewer
  // instructions a step, docs/patch-contacts.md 9).
  auto surelyInside = [r2_b](double c0, const Vec2& g) {
    const double m = std::sqrt(g.squaredNorm() * r2_b);
    return c0 - m > 1e-9 * (std::abs(c0) + m);
  };
  if (!surelyInside(fr.d0, fr.dg)) clip.clip(fr.d0, fr.dg);  // no tension: keep overlap >= 0
  // Keep core gap h_b - h_a >= 0: B's face in front of A's. Without it two faces on the far sides of the
  // pair (A's side face and B's opposite side face, normals opposed but facing away from each other) would
  // make a "patch" as deep as a grain.
  const double gap0 = hb0 - ha0;
  const Vec2 gap_g = hbg - hag;
  if (!surelyInside(gap0, gap_g)) clip.clip(gap0, gap_g);
  mom = areaMoments(clip.cur());
  // A patch thinner than round-off of the face sizes is none (the features carry it).
  const double scale = sa.face_radius[fa] + sb.face_radius[fb];
  if (!(mom.area > 1e-12 * scale * scale)) return 0.0;
  return mom.area;
}

/// The pull of the zero-overlap line (docs/patch-contacts.md 11). The patch's elastic energy is
/// U = (k_n / 2A) int_P delta^2 dA over the clipped polygon P (section 3); the four springs k_n w_i delta_i
/// give only the first part of its gradient, (k_n / A) int_P delta d(delta). Where the no-tension clip cuts
/// P along the line delta = 0, that line moves with the pose and changes A while int delta^2 stays (delta
/// is 0 on it), so dU has a second part -(U / A) dA: a pull of density k_n <delta^2> / (2 A |grad delta|)
/// along the cut edge (length L_0), i.e. k_n t at its midpoint x_0 with t = <delta^2> L_0 / (2 A |grad
/// delta|). Without it the law is not a gradient: a face lifting off by tilting got back k_n h^2 / 4 for
/// the k_n h^2 / 6 it stores (a strip of depth h: force k_n h / 2, dU/dh = k_n h / 3), and Voronoi columns
/// gained 2 % of their released energy. The pull is spread over the four points (shares -t/4 (1 + r_i .
/// S^-1 (x_0 - c))), exact in force and moment since the points reproduce S. Left out: the same boundary
/// term on the edges that come from the faces' own rims, (k_n / 2A) (delta^2 - <delta^2>) per unit of
/// their normal motion, which is zero at uniform overlap and acts only when tilted faces slide.
void zeroLinePull(const Polygon2& poly, const AreaMoments& m, const PatchFrame& fr, const Vec2* p2,
                  PatchManifold& out) {
  const double gn = fr.dg.norm();
  if (!(gn > 0.0) || !(m.area > 0.0) || poly.n < 3) return;
  // Each vertex's overlap once (this runs for every face patch of every step).
  std::array<double, kPatchMaxPolygon> ov;
  double dmax = 0.0;
  for (int k = 0; k < poly.n; ++k) dmax = std::max(dmax, ov[k] = fr.overlap(poly.p[k]));
  // A vertex made by the clip lies on the line to round-off of d0 + dg . p, far below 1e-9 of the deepest.
  const double tol = 1e-9 * dmax;
  int k0 = -1;
  for (int k = 0; k < poly.n; ++k) {
    const int k1 = k + 1 == poly.n ? 0 : k + 1;
    if (ov[k] <= tol && ov[k1] <= tol) {
      k0 = k;
      break;
    }
  }
  if (k0 < 0) return;
  const Vec2& pa = poly.p[k0];
  const Vec2& pb = poly.p[k0 + 1 == poly.n ? 0 : k0 + 1];
  const double len = (pb - pa).norm();
  double mean_sq = 0.0;
  for (int i = 0; i < 4; ++i) mean_sq += out.points[i].weight * out.points[i].overlap * out.points[i].overlap;
  const double t = mean_sq * len / (2.0 * m.area * gn);
  if (!(t > 0.0)) return;
  const double det = m.sxx * m.syy - m.sxy * m.sxy;
  if (!(det > 0.0)) return;
  const Vec2 d = 0.5 * (pa + pb) - m.centroid;
  const Vec2 sd((m.syy * d.x() - m.sxy * d.y()) / det, (m.sxx * d.y() - m.sxy * d.x()) / det);  // S^-1 d
  for (int i = 0; i < 4; ++i) out.points[i].tension = -0.25 * t * (1.0 + (p2[i] - m.centroid).dot(sd));
}

/// The four points c +- sqrt(2 l1) e1, c +- sqrt(2 l2) e2 on the principal axes of the patch, weights 1/4:
/// for any field affine in p (the overlap is), their weighted sum and first moment equal the area mean and
/// the area-weighted first moment over the polygon exactly (docs/patch-contacts.md 2).
void patchPoints(const Polygon2& poly, const AreaMoments& m, const PatchFrame& fr, PatchManifold& out) {
  const double half_tr = 0.5 * (m.sxx + m.syy);
  const double hx = 0.5 * (m.sxx - m.syy);
  const double dev = std::sqrt(hx * hx + m.sxy * m.sxy);
  const double l1 = half_tr + dev;
  const double l2 = std::max(0.0, half_tr - dev);
  Vec2 e1;
  if (dev > 1e-9 * half_tr) {
    // The eigenvector of l1 of [[hx, sxy], [sxy, -hx]] + half_tr I, from whichever row has no cancellation
    // (hx + dev, or dev - hx, both >= dev); oriented with e1.x >= 0 as the half angle of atan2 gave it
    // (the point order, so the sum order of the four forces, stays that of the trigonometric form; no
    // atan2, sin or cos per patch).
    e1 = hx >= 0.0 ? Vec2(hx + dev, m.sxy) : Vec2(m.sxy, dev - hx);
    if (e1.x() < 0.0) e1 = -e1;
    e1 /= e1.norm();
  } else {
    // Isotropic second moments: every orthonormal pair is exact; take the direction of the vertex farthest
    // from the centroid, which depends on the polygon only (not on the in-plane basis).
    double best = -1.0;
    e1 = Vec2::UnitX();
    for (int k = 0; k < poly.n; ++k) {
      const Vec2 d = poly.p[k] - m.centroid;
      if (d.squaredNorm() > best) best = d.squaredNorm(), e1 = d;
    }
    e1 = best > 0.0 ? Vec2(e1 / std::sqrt(best)) : Vec2::UnitX();
  }
  const Vec2 e2(-e1.y(), e1.x());
  const double s1 = std::sqrt(2.0 * l1);
  const double s2 = std::sqrt(2.0 * l2);
  const Vec2 p2[4] = {m.centroid + s1 * e1, m.centroid - s1 * e1, m.centroid + s2 * e2, m.centroid - s2 * e2};
  out.count = 4;
  double sum = 0.0;
  for (int i = 0; i < 4; ++i) {
    ManifoldPoint& mp = out.points[i];
    mp.point = fr.point(p2[i]);
    mp.normal = fr.n;
    mp.overlap = std::max(0.0, fr.overlap(p2[i]));
    mp.weight = 0.25;
    mp.tension = 0.0;
    sum += mp.weight * mp.overlap;
  }
  out.mean_overlap = sum;
  zeroLinePull(poly, m, fr, p2, out);
}

/// Angle between A's face fa and B's inward face fb [rad].
double faceAngle(const PosedCore& a, int fa, const PosedCore& b, int fb) {
  const Vec3 na = a.faceNormal(fa), nb = b.faceNormal(fb);
  const double c = -na.dot(nb);
  const double sn = na.cross(nb).norm();
  return std::atan2(sn, c);
}

/// The manifold of the face pair (fa, fb) from its clipped polygon; `angle_rad` goes to face_angle_rad.
void fillFacePatch(int fa, int fb, const Polygon2& poly, const PatchFrame& fr, const AreaMoments& mom,
                   double angle_rad, PatchManifold& out) {
  // Every field is set below (count, points and mean_overlap by patchPoints): no zeroing of the record.
  out.kind = ManifoldKind::kFaceFace;
  out.face_a = fa;
  out.face_b = fb;
  out.face_angle_rad = angle_rad;
  out.normal = fr.n;
  out.area = mom.area;
  out.centroid = fr.point(mom.centroid);
  patchPoints(poly, mom, fr, out);
}

/// Face-face search with reach widened by `extra`; fills `out` for the best pair when `out` is non-null.
bool facePatchImpl(const PosedCore& a, const PosedCore& b, const CullCodes& codes, double extra,
                   CandidateCounts* counts, PatchManifold* out, PatchPolygon* polygon) {
  const PatchShape& sa = *a.shape;
  const PatchShape& sb = *b.shape;
  const int nfa = static_cast<int>(sa.face_normal.size());
  const int nfb = static_cast<int>(sb.face_normal.size());
  const double reach = a.r_s + b.r_s + extra;
  const double cos_tol = std::cos(kPatchAngleTol);
  double best_volume = 0.0;
  int best_fa = -1, best_fb = -1;
  ClipBuffers clip;
  Polygon2 best_poly;
  PatchFrame fr, best_fr;
  AreaMoments mom, best_mom;
  for (int fa = 0; fa < nfa; ++fa) {
    if (codes.face_a[fa] != 0) continue;
    const Vec3& na = a.face_normal[fa];
    for (int fb = 0; fb < nfb; ++fb) {
      if (codes.face_b[fb] != 0) continue;
      if (counts) ++counts->ff_after_outcode;
      if (-na.dot(b.face_normal[fb]) < cos_tol) continue;
      if (counts) ++counts->ff_after_normal;
      const double rr = sa.face_radius[fa] + sb.face_radius[fb] + reach;
      if ((a.face_center[fa] - b.face_center[fb]).squaredNorm() >= rr * rr) continue;
      if (counts) ++counts->ff_after_sphere;
      const double area = clipFacePair(a, fa, b, fb, extra, clip, fr, mom);
      if (area <= 0.0) continue;
      // Overlap volume: area times the overlap at the centroid (the overlap is affine, so that is its mean).
      // Zero (faces exactly at the reach) is no contact, as `dist < reach` is strict for the features.
      const double volume = area * std::max(0.0, fr.overlap(mom.centroid));
      if (!(volume > 0.0)) continue;
      if (counts) ++counts->ff_patch;
      if (volume > best_volume || best_fa < 0) {
        best_volume = volume;
        best_fa = fa, best_fb = fb;
        best_poly.n = clip.cur().n;
        std::copy_n(clip.cur().p.begin(), best_poly.n, best_poly.p.begin());
        best_fr = fr, best_mom = mom;
      }
    }
  }
  if (best_fa < 0) return false;
  if (out)
    fillFacePatch(best_fa, best_fb, best_poly, best_fr, best_mom, faceAngle(a, best_fa, b, best_fb), *out);
  if (polygon) {
    polygon->count = best_poly.n;
    for (int k = 0; k < best_poly.n; ++k) {
      polygon->vert[k] = best_fr.point(best_poly.p[k]);
      polygon->overlap[k] = std::max(0.0, best_fr.overlap(best_poly.p[k]));
    }
  }
  return true;
}

/// One touching feature pair of the fallback.
using FeatureContact = PointContact;

/// Bounded collection of feature contacts: past capacity the shallowest is replaced by a deeper one.
struct ContactBuffer {
  int n = 0;
  std::array<FeatureContact, kPatchMaxFeatureContacts> c;
  void add(const FeatureContact& fc) {
    if (n < kPatchMaxFeatureContacts) {
      c[n++] = fc;
      return;
    }
    int low = 0;
    for (int i = 1; i < n; ++i)
      if (c[i].overlap < c[low].overlap) low = i;
    if (fc.overlap > c[low].overlap) c[low] = fc;
  }
};

/// Gathers (into `buf`, when non-null) and counts the touching vertex-face, face-vertex and edge-edge pairs
/// with reach r_a + r_b + extra.
/// The closest pair of core points among the feature pairs whose exact distance was computed.
struct ClosestPair {
  double dist = 1e300;
  Vec3 pa = Vec3::Zero(), pb = Vec3::Zero();  ///< on A, on B [m]
  void offer(double d, const Vec3& on_a, const Vec3& on_b) {
    if (d < dist) dist = d, pa = on_a, pb = on_b;
  }
};

void gatherFeatures(const PosedCore& a, const PosedCore& b, const CullCodes& codes, double extra,
                    CandidateCounts* counts, ContactBuffer* buf, ClosestPair* closest = nullptr) {
  const PatchShape& sa = *a.shape;
  const PatchShape& sb = *b.shape;
  const double ra = a.r_s + 0.5 * extra;
  const double reach = a.r_s + b.r_s + extra;
  // Vertices of `pv` against the faces of `pf`; v_is_a says which grain pv is (normals point from A to B).
  auto vertexFace = [&](const PosedCore& pv, const std::array<std::uint64_t, kPatchMaxVerts>& vcode,
                        const PosedCore& pf, const FaceLanes& lanes_f, bool v_is_a) {
    const PatchShape& sv = *pv.shape;
    const PatchShape& sf = *pf.shape;
    const int nf = static_cast<int>(sf.face_normal.size());
    for (std::size_t v = 0; v < sv.vert.size(); ++v) {
      if (vcode[v] != 0) continue;
      if (counts) counts->vf_after_outcode += nf;
      const Vec3& p = pv.vert[v];
      // The faces whose plane p is within the reach of (was: every face, `d = n_f.dot(p - c_f)` and
      // `if (d >= reach || d <= -reach) continue;`), lowest first as that loop went.
      for (std::uint64_t near = nearFaces(p, lanes_f, reach); near != 0; near &= near - 1) {
        const int f = std::countr_zero(near);
        if (counts) ++counts->vf_after_plane;
        const double rr = sf.face_radius[f] + reach;
        if ((p - pf.face_center[f]).squaredNorm() >= rr * rr) continue;
        if (counts) ++counts->vf_after_sphere;
        const int f0 = sf.face_begin[f];
        const Vec3 cp =
            closestPointPolygon(p, pf.vert, &sf.face_vert[f0], sf.face_begin[f + 1] - f0, pf.face_normal[f]);
        const double dist = (cp - p).norm();
        if (closest) closest->offer(dist, v_is_a ? p : cp, v_is_a ? cp : p);
        if (!(dist < reach) || dist <= 1e-300) continue;
        if (counts) ++counts->vf_touching;
        if (buf) {
          const Vec3 pa = v_is_a ? p : cp;
          const Vec3 n = v_is_a ? Vec3((cp - p) / dist) : Vec3((p - cp) / dist);
          const double delta = reach - dist;
          buf->add({pa + n * (ra - 0.5 * delta), n, delta});
        }
      }
    }
  };
  vertexFace(a, codes.vert_a, b, codes.lanes_b, true);
  vertexFace(b, codes.vert_b, a, codes.lanes_a, false);

  const int nea = static_cast<int>(sa.edge.size());
  const int neb = static_cast<int>(sb.edge.size());
  // B's edges that survive the outcode test, once (a stack list of indices).
  // Edge midpoints from the world vertices (the edge balls' centres), so no world edge array is posed.
  std::array<int, 3 * kPatchMaxVerts> live_b;
  std::array<Vec3, 3 * kPatchMaxVerts> mid_b;
  int n_live_b = 0;
  for (int e = 0; e < neb && n_live_b < static_cast<int>(live_b.size()); ++e) {
    if ((codes.vert_b[sb.edge[e][0]] & codes.vert_b[sb.edge[e][1]]) == 0) {
      mid_b[n_live_b] = 0.5 * (b.vert[sb.edge[e][0]] + b.vert[sb.edge[e][1]]);
      live_b[n_live_b++] = e;
    }
  }
  for (int ea = 0; ea < nea; ++ea) {
    const Vec3& p0 = a.vert[sa.edge[ea][0]];
    const Vec3& p1 = a.vert[sa.edge[ea][1]];
    if ((codes.vert_a[sa.edge[ea][0]] & codes.vert_a[sa.edge[ea][1]]) != 0) continue;
    if (counts) counts->ee_after_outcode += n_live_b;
    const Vec3 mid_a = 0.5 * (p0 + p1);
    for (int k = 0; k < n_live_b; ++k) {
      const int eb = live_b[k];
      const double rr = sa.edge_radius[ea] + sb.edge_radius[eb] + reach;
      if ((mid_a - mid_b[k]).squaredNorm() >= rr * rr) continue;
      if (counts) ++counts->ee_after_sphere;
      Vec3 ca, cb;
      closestSegmentSegment(p0, p1, b.vert[sb.edge[eb][0]], b.vert[sb.edge[eb][1]], ca, cb);
      const double dist = (cb - ca).norm();
      if (closest) closest->offer(dist, ca, cb);
      if (!(dist < reach) || dist <= 1e-300) continue;
      if (counts) ++counts->ee_touching;
      if (buf) {
        const Vec3 n = (cb - ca) / dist;
        const double delta = reach - dist;
        buf->add({ca + n * (ra - 0.5 * delta), n, delta});
      }
    }
  }
}

/// Reduces the contacts to at most four (deepest; farthest from it; largest triangle; largest quad: the idea
/// of the area-maximising reductions of Bullet and Jolt, our own code, not checked against theirs) with
/// weights proportional to overlap, so that a contact entering at zero overlap enters at zero weight
/// (continuity).
void reduceFeatures(const ContactBuffer& buf, double scale, PatchManifold& out) {
  out = PatchManifold{};
  if (buf.n == 0) return;
  out.kind = ManifoldKind::kFeatures;
  Vec3 nsum = Vec3::Zero();
  for (int i = 0; i < buf.n; ++i) nsum += buf.c[i].overlap * buf.c[i].normal;
  const Vec3 nbar = nsum.norm() > 0.0 ? Vec3(nsum.normalized()) : buf.c[0].normal;
  auto tang = [&](const Vec3& d) { return Vec3(d - d.dot(nbar) * nbar); };
  std::array<int, kManifoldMaxPoints> pick{};
  int np = 0;
  int i1 = 0;
  for (int i = 1; i < buf.n; ++i)
    if (buf.c[i].overlap > buf.c[i1].overlap) i1 = i;
  pick[np++] = i1;
  const double tol2 = 1e-12 * scale * scale;
  int i2 = -1;
  double best = tol2;
  for (int i = 0; i < buf.n; ++i) {
    const double d2 = tang(buf.c[i].point - buf.c[i1].point).squaredNorm();
    if (d2 > best) best = d2, i2 = i;
  }
  if (i2 >= 0) {
    pick[np++] = i2;
    const Vec3 e12 = buf.c[i2].point - buf.c[i1].point;
    int i3 = -1;
    double best3 = 1e-6 * best;  // |e12 x d| below 1e-6 |e12|^2: within 1e-6 |e12| of the line, collinear
    double sign3 = 1.0;
    for (int i = 0; i < buf.n; ++i) {
      const double s = e12.cross(buf.c[i].point - buf.c[i1].point).dot(nbar);
      if (std::abs(s) > best3) best3 = std::abs(s), i3 = i, sign3 = s > 0.0 ? 1.0 : -1.0;
    }
    if (i3 >= 0) {
      pick[np++] = i3;
      // Fourth: the point farthest outside the triangle (largest area added), triangle oriented by sign3.
      const int tri[3] = {i1, i2, i3};
      int i4 = -1;
      double best4 = 1e-6 * best;
      for (int i = 0; i < buf.n; ++i) {
        for (int k = 0; k < 3; ++k) {
          const Vec3& p = buf.c[tri[k]].point;
          const Vec3& q = buf.c[tri[(k + 1) % 3]].point;
          const double s = -sign3 * (q - p).cross(buf.c[i].point - p).dot(nbar);
          if (s > best4) best4 = s, i4 = i;
        }
      }
      if (i4 >= 0) pick[np++] = i4;
    }
  }
  double dsum = 0.0;
  for (int k = 0; k < np; ++k) dsum += buf.c[pick[k]].overlap;
  out.count = np;
  Vec3 centroid = Vec3::Zero(), nw = Vec3::Zero();
  double mean = 0.0;
  for (int k = 0; k < np; ++k) {
    const FeatureContact& fc = buf.c[pick[k]];
    ManifoldPoint& mp = out.points[k];
    mp.point = fc.point;
    mp.normal = fc.normal;
    mp.overlap = fc.overlap;
    mp.weight = fc.overlap / dsum;
    centroid += mp.weight * mp.point;
    nw += mp.weight * mp.normal;
    mean += mp.weight * mp.overlap;
  }
  out.centroid = centroid;
  out.normal = nw.normalized();
  out.mean_overlap = mean;
}

/// Counts the grain pair and all its feature pairs; true when the grains' bounding balls are apart.
bool grainsApart(const PosedCore& a, const PosedCore& b, double reach, CandidateCounts* counts) {
  const PatchShape& sa = *a.shape;
  const PatchShape& sb = *b.shape;
  if (counts) {
    ++counts->grain_pairs;
    counts->vf_total += static_cast<long long>(sa.vert.size() * sb.face_normal.size() +
                                               sb.vert.size() * sa.face_normal.size());
    counts->ee_total += static_cast<long long>(sa.edge.size() * sb.edge.size());
    counts->ff_total += static_cast<long long>(sa.face_normal.size() * sb.face_normal.size());
  }
  const double rr = a.shape->reach + b.shape->reach + reach;
  const bool apart = (a.center - b.center).squaredNorm() >= rr * rr;
  if (apart && counts) ++counts->grain_rejected;
  return apart;
}

/// A core whose face normals and centres are world arrays, for the searches that read every face's (the
/// outcodes, the face pairs' tests, the vertex-face pairs, the floor's face patches): `c` itself when it
/// has them, else a copy that points at its own buffers, posed here once by faceNormal and faceCenter (the
/// same expressions, so the same bits). Not copyable: the copy would point at the original's buffers.
class WithFaceArrays {
 public:
  explicit WithFaceArrays(const PosedCore& c) : core_(c) {
    const int nf = static_cast<int>(c.shape->face_normal.size());
    if (!c.face_normal) {
      for (int f = 0; f < nf; ++f) normal_[f] = c.faceNormal(f);
      core_.face_normal = normal_.data();
    }
    if (!c.face_center) {
      for (int f = 0; f < nf; ++f) center_[f] = c.faceCenter(f);
      core_.face_center = center_.data();
    }
  }
  WithFaceArrays(const WithFaceArrays&) = delete;
  WithFaceArrays& operator=(const WithFaceArrays&) = delete;
  const PosedCore& core() const { return core_; }

 private:
  PosedCore core_;
  std::array<Vec3, kPatchMaxFaces> normal_, center_;  // left unset where the core had the array
};

}  // namespace

PatchShapeResult makePatchShape(const ConvexPolyhedron& core) {
  PatchShapeResult r;
  const int nv = static_cast<int>(core.vertices.size());
  const int nf = static_cast<int>(core.faces.size());
  if (nv > kPatchMaxVerts) {
    r.error = "core has " + std::to_string(nv) +
              " vertices, more than kPatchMaxVerts = " + std::to_string(kPatchMaxVerts);
    return r;
  }
  if (nf > kPatchMaxFaces) {
    r.error = "core has " + std::to_string(nf) +
              " faces, more than kPatchMaxFaces = " + std::to_string(kPatchMaxFaces);
    return r;
  }
  PatchShapeData s;
  s.vert = core.vertices;
  s.face_begin.push_back(0);
  std::map<std::pair<int, int>, int> edge_index;  // build time only
  for (int f = 0; f < nf; ++f) {
    const auto& ring = core.faces[f];
    const int n = static_cast<int>(ring.size());
    if (n < 3 || n > kPatchMaxFaceVerts) {
      r.error = "face " + std::to_string(f) + " has " + std::to_string(n) +
                " vertices, outside [3, kPatchMaxFaceVerts = " + std::to_string(kPatchMaxFaceVerts) + "]";
      return r;
    }
    Vec3 newell = Vec3::Zero(), mean = Vec3::Zero();
    for (int k = 0; k < n; ++k) {
      const Vec3& p = core.vertices[ring[k]];
      const Vec3& q = core.vertices[ring[(k + 1) % n]];
      newell += Vec3((p.y() - q.y()) * (p.z() + q.z()), (p.z() - q.z()) * (p.x() + q.x()),
                     (p.x() - q.x()) * (p.y() + q.y()));
      mean += p;
      s.face_vert.push_back(static_cast<PatchVertIndex>(ring[k]));
      const std::pair<int, int> key(std::min(ring[k], ring[(k + 1) % n]),
                                    std::max(ring[k], ring[(k + 1) % n]));
      edge_index.emplace(key, 0);
    }
    mean /= n;
    double rad = 0.0;
    for (int k = 0; k < n; ++k) rad = std::max(rad, (core.vertices[ring[k]] - mean).norm());
    s.face_begin.push_back(static_cast<int>(s.face_vert.size()));
    s.face_normal.push_back(newell.normalized());
    s.face_radius.push_back(rad);
  }
  for (const auto& [key, unused] : edge_index) {
    (void)unused;
    s.edge.push_back({static_cast<PatchVertIndex>(key.first), static_cast<PatchVertIndex>(key.second)});
    s.edge_radius.push_back(0.5 * (core.vertices[key.first] - core.vertices[key.second]).norm());
  }
  if (static_cast<int>(s.edge.size()) > 3 * kPatchMaxVerts) {
    r.error = "core has " + std::to_string(s.edge.size()) + " edges, more than 3 kPatchMaxVerts";
    return r;
  }
  for (const Vec3& v : s.vert) s.reach = std::max(s.reach, v.norm());
  s.bind();
  r.shape = std::move(s);
  return r;
}

PatchShapeData& PatchShapeData::operator=(const PatchShapeData& o) {
  if (this == &o) return *this;
  vert = o.vert;
  face_begin = o.face_begin;
  face_vert = o.face_vert;
  face_normal = o.face_normal;
  face_radius = o.face_radius;
  edge = o.edge;
  edge_radius = o.edge_radius;
  reach = o.reach;
  bind();
  return *this;
}

PatchShapeData& PatchShapeData::operator=(PatchShapeData&& o) noexcept {
  vert = std::move(o.vert);
  face_begin = std::move(o.face_begin);
  face_vert = std::move(o.face_vert);
  face_normal = std::move(o.face_normal);
  face_radius = std::move(o.face_radius);
  edge = std::move(o.edge);
  edge_radius = std::move(o.edge_radius);
  reach = o.reach;
  bind();
  o.bind();
  return *this;
}

void PatchShapeData::bind() {
  view_.vert = vert;
  view_.face_begin = face_begin;
  view_.face_vert = face_vert;
  view_.face_normal = face_normal;
  view_.face_radius = face_radius;
  view_.edge = edge;
  view_.edge_radius = edge_radius;
  view_.reach = reach;
}

PosedCore PosedGrain::view() const {
  PosedCore c;
  c.shape = shape;
  c.vert = vert.data();
  c.face_normal = face_normal.data();
  c.face_center = face_center.data();
  c.center = x;
  c.r_s = r_s;
  return c;
}

PosedGrain poseGrain(const PatchShape& shape, const Vec3& x, const Quat& q, double r_s) {
  PosedGrain g;
  g.shape = &shape;
  g.x = x;
  g.r_s = r_s;
  const Mat3 rot = q.normalized().toRotationMatrix();
  for (const Vec3& v : shape.vert) g.vert.push_back(x + rot * v);
  for (const Vec3& n : shape.face_normal) g.face_normal.push_back(rot * n);
  for (int f = 0; f < static_cast<int>(shape.face_normal.size()); ++f)
    g.face_center.push_back(x + rot * shape.bodyFaceCenter(f));
  return g;
}

namespace {

/// The feature fallback from the pair's outcodes at reach r_a + r_b: the touching vertex-face, face-vertex
/// and edge-edge contacts, reduced into `out`.
void featuresFromCodes(const PosedCore& a, const PosedCore& b, const CullCodes& codes,
                       CandidateCounts* counts, PatchManifold& out) {
  ContactBuffer buf;
  gatherFeatures(a, b, codes, 0.0, counts, &buf);
  reduceFeatures(buf, a.shape->reach + b.shape->reach, out);
}

}  // namespace

bool faceFacePatch(const PosedCore& a_in, const PosedCore& b_in, PatchManifold& out, CandidateCounts* counts,
                   PatchPolygon* polygon) {
  const double reach = a_in.r_s + b_in.r_s;
  if (grainsApart(a_in, b_in, reach, counts)) return false;
  const WithFaceArrays pa(a_in), pb(b_in);
  const PosedCore &a = pa.core(), &b = pb.core();
  CullCodes codes;
  codes.compute(a, b, reach);
  return facePatchImpl(a, b, codes, 0.0, counts, &out, polygon);
}

namespace {

// The clip of one face pair into `out` (kind kFaceFace) when it has positive area and overlap volume.
// `angle` [rad]: the face angle to record, or < 0 to compute it (faceAngle) once the clip succeeded.
bool clipAndFillFacePatch(const PosedCore& a, int fa, const PosedCore& b, int fb, double angle,
                          PatchManifold& out) {
  ClipBuffers clip;
  PatchFrame fr;
  AreaMoments mom;
  const double area = clipFacePair(a, fa, b, fb, 0.0, clip, fr, mom);
  if (area <= 0.0) return false;
  if (!(area * std::max(0.0, fr.overlap(mom.centroid)) > 0.0)) return false;
  fillFacePatch(fa, fb, clip.cur(), fr, mom, angle < 0.0 ? faceAngle(a, fa, b, fb) : angle, out);
  return true;
}

}  // namespace

bool faceFacePatchOf(const PosedCore& a, int fa, const PosedCore& b, int fb, PatchManifold& out) {
  if (-a.faceNormal(fa).dot(b.faceNormal(fb)) < std::cos(kPatchAngleTol)) return false;
  return clipAndFillFacePatch(a, fa, b, fb, -1.0, out);
}

bool fullWeightFacePatchOf(const PosedCore& a, int fa, const PosedCore& b, int fb, PatchManifold& out) {
  // The angle first, without atan2 where it is clear: with c = -n_a . n_b > 0 and s = |n_a x n_b| the
  // angle is atan2(s, c), at most kPatchAngleTol / 2 exactly when s <= tan(kPatchAngleTol / 2) c. Outside a
  // band of +-10 % in tan about that limit (about +-0.25 degrees, some 1e13 times the round-off of s^2, c^2
  // and atan2) the squared test decides the same; inside it atan2 is evaluated as faceAngle does, so the
  // answer is faceFacePatchOf's followed by patchBlendWeight >= 1 in every case, and the clip is skipped for
  // pairs that would fail it on the angle. Rejected: comparing cosines alone (no band), which would decide
  // differently from atan2 at round-off next to the limit.
  static const double t_lo = std::tan(0.5 * kPatchAngleTol);
  static const double below2 = (0.9 * t_lo) * (0.9 * t_lo), above2 = (1.1 * t_lo) * (1.1 * t_lo);
  const Vec3 na = a.faceNormal(fa);
  const Vec3 nb = b.faceNormal(fb);
  const double c = -na.dot(nb);
  if (c < std::cos(kPatchAngleTol)) return false;
  const double s2 = na.cross(nb).squaredNorm();
  const double c2 = c * c;
  if (s2 >= above2 * c2) return false;
  double angle = 0.0;  // left at 0 below the band: any angle up to the limit has the full weight
  if (s2 > below2 * c2) {
    angle = faceAngle(a, fa, b, fb);
    if (patchBlendWeight(angle) < 1.0) return false;
  }
  return clipAndFillFacePatch(a, fa, b, fb, angle, out);
}

PatchManifold featureManifold(const PosedCore& a_in, const PosedCore& b_in, CandidateCounts* counts) {
  PatchManifold out;
  const double reach = a_in.r_s + b_in.r_s;
  if (grainsApart(a_in, b_in, reach, counts)) return out;
  const WithFaceArrays pa(a_in), pb(b_in);
  const PosedCore &a = pa.core(), &b = pb.core();
  CullCodes codes;
  codes.compute(a, b, reach);
  if (!counts && codes.separated(*a.shape, *b.shape)) return out;
  featuresFromCodes(a, b, codes, counts, out);
  return out;
}

bool separatedByPlane(const PosedCore& a, const PosedCore& b, const SeparatingPlane& s) {
  if (s.side < 0) return false;
  const double reach = a.r_s + b.r_s;
  if (s.side == 2) {
    const Vec3& n = s.axis;
    const int na = static_cast<int>(a.shape->vert.size()), nb = static_cast<int>(b.shape->vert.size());
    double top_a = -1e300;
    for (int v = 0; v < na; ++v) top_a = std::max(top_a, n.dot(a.vert[v]));
    const double need = top_a + kPatchReachFactor * reach;
    for (int v = 0; v < nb; ++v)
      if (!(n.dot(b.vert[v]) >= need)) return false;
    return true;
  }
  const PosedCore& pf = s.side == 0 ? a : b;  // the face's core
  const PosedCore& pv = s.side == 0 ? b : a;  // the vertices' core
  const Vec3 n = pf.faceNormal(s.face);
  const Vec3 c = pf.faceCenter(s.face);
  const int nv = static_cast<int>(pv.shape->vert.size());
  // The same expression as outcodes(), so a plane found there is confirmed here on the same pose.
  for (int v = 0; v < nv; ++v)
    if (!(n.dot(pv.vert[v] - c) >= reach)) return false;
  return true;
}

namespace {

/// A separating axis for a pair that touches nowhere and has no separating face plane (cores apart across
/// an edge or a corner, common between diagonal neighbours of a packing): the direction between the
/// closest points of the feature pairs within 2 (r_a + r_b), which for two convex cores is the axis of
/// largest separation when it is their true closest pair; else the line of centres. Kept only if
/// separatedByPlane confirms it, so a poor guess costs this call and nothing after.
SeparatingPlane findSeparatingAxis(const PosedCore& a, const PosedCore& b) {
  const double reach = a.r_s + b.r_s;
  CullCodes codes;
  codes.compute(a, b, 2.0 * reach);
  ClosestPair closest;
  gatherFeatures(a, b, codes, reach, nullptr, nullptr, &closest);
  SeparatingPlane s;
  s.side = 2;
  if (closest.dist < 1e300 && closest.dist > 0.0) {
    s.axis = (closest.pb - closest.pa) / closest.dist;
    if (separatedByPlane(a, b, s)) return s;
  }
  const Vec3 d = b.center - a.center;
  if (d.squaredNorm() > 0.0) {
    s.axis = d.normalized();
    if (separatedByPlane(a, b, s)) return s;
  }
  return SeparatingPlane{};
}

}  // namespace

PatchManifold computePatchManifold(const PosedCore& a_in, const PosedCore& b_in, CandidateCounts* counts,
                                   PatchPolygon* polygon, SeparatingPlane* separating,
                                   PatchManifold* blend_features) {
  PatchManifold out;
  if (separating) *separating = SeparatingPlane{};
  const double reach = a_in.r_s + b_in.r_s;
  if (grainsApart(a_in, b_in, reach, counts)) return out;
  const WithFaceArrays pa(a_in), pb(b_in);
  const PosedCore &a = pa.core(), &b = pb.core();
  CullCodes codes;
  codes.compute(a, b, reach);
  if (!counts) {  // counting runs every level
    const SeparatingPlane sep = codes.separatingFace(*a.shape, *b.shape);
    if (sep.side >= 0) {
      if (separating) *separating = sep;
      return out;
    }
  }
  if (facePatchImpl(a, b, codes, 0.0, counts, &out, polygon)) {
    // featureManifold's own outcodes would be these (the same reach, and no face plane separates: the
    // test above), so its grainsApart, outcodes and plane test are not repeated (about 18,000 Ir a blended
    // pair, a twentieth of the flow's instructions, docs/patch-contacts.md 9, fifth sitting).
    if (blend_features && patchBlendWeight(out.face_angle_rad) < 1.0)
      featuresFromCodes(a, b, codes, counts, *blend_features);
    return out;
  }
  if (polygon) polygon->count = 0;
  featuresFromCodes(a, b, codes, counts, out);
  if (separating && out.kind == ManifoldKind::kNone) *separating = findSeparatingAxis(a, b);
  return out;
}

bool facePlanePatch(const PosedCore& a_in, const Vec3& n, double offset_m, PatchManifold& out) {
  const WithFaceArrays pa(a_in);
  const PosedCore& a = pa.core();
  const PatchShape& sa = *a.shape;
  const int nf = static_cast<int>(sa.face_normal.size());
  const double cos_tol = std::cos(kPatchAngleTol);
  // u x w = n; any in-plane basis (nothing below depends on which).
  const Vec3 helper = std::abs(n.x()) < 0.6 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 u = n.cross(helper).normalized();
  const Vec3 w = n.cross(u);
  double best_volume = 0.0;
  int best_f = -1;
  Polygon2 best_poly;
  PatchFrame best_fr;
  AreaMoments best_mom;
  for (int f = 0; f < nf; ++f) {
    const Vec3& nfw = a.face_normal[f];
    const double c = nfw.dot(n);
    if (c < cos_tol) continue;
    const int f0 = sa.face_begin[f], nv = sa.face_begin[f + 1] - f0;
    // Cheap reject: the face's lowest vertex must be within r_s of the plane.
    double gmin = 1e300;
    for (int k = 0; k < nv; ++k) gmin = std::min(gmin, offset_m - n.dot(a.vert[sa.face_vert[f0 + k]]));
    if (!(gmin < a.r_s)) continue;
    PatchFrame fr;
    fr.n = n;
    fr.u = u;
    fr.w = w;
    const Vec3 center_f = a.faceCenter(f);
    const double gap_c = offset_m - n.dot(center_f);
    fr.o = center_f + gap_c * n;  // the face centre's foot on the plane
    // The core face above the plane point o + P lies at height h(P) = gap_c + (nf . P) / (nf . n) (on the
    // grain side, along -n); delta = r_s - h; the contact point is delta / 2 into the wall, where the vertex
    // rule's base + n (r_s - delta / 2) puts it.
    fr.d0 = a.r_s - gap_c;
    fr.dg = Vec2(-nfw.dot(u) / c, -nfw.dot(w) / c);
    fr.m0 = 0.5 * fr.d0;
    fr.mg = 0.5 * fr.dg;
    Polygon2 buf[2];
    buf[0].n = nv;
    for (int k = 0; k < nv; ++k) {  // CCW about nf ~ n: CCW in (u, w)
      const Vec3 d = a.vert[sa.face_vert[f0 + k]] - fr.o;
      buf[0].p[k] = Vec2(d.dot(u), d.dot(w));
    }
    const Polygon2& poly = clipHalfPlane(buf[0], fr.d0, fr.dg, buf[1]) ? buf[1] : buf[0];  // no tension
    const AreaMoments mom = areaMoments(poly);
    const double scale = sa.face_radius[f];
    if (!(mom.area > 1e-12 * scale * scale)) continue;
    const double volume = mom.area * std::max(0.0, fr.overlap(mom.centroid));
    if (!(volume > 0.0)) continue;
    if (volume > best_volume || best_f < 0) {
      best_volume = volume;
      best_f = f;
      best_poly.n = poly.n;
      std::copy_n(poly.p.begin(), poly.n, best_poly.p.begin());
      best_fr = fr, best_mom = mom;
    }
  }
  if (best_f < 0) return false;
  out = PatchManifold{};
  out.kind = ManifoldKind::kFaceFace;
  out.face_a = best_f;
  out.face_b = -1;
  const Vec3& nfw = a.face_normal[best_f];
  out.face_angle_rad = std::atan2(nfw.cross(n).norm(), nfw.dot(n));
  out.normal = n;
  out.area = best_mom.area;
  out.centroid = best_fr.point(best_mom.centroid);
  patchPoints(best_poly, best_mom, best_fr, out);
  return true;
}

PatchManifold reducePointContacts(const PointContact* contacts, int n, double scale) {
  ContactBuffer buf;
  for (int i = 0; i < n; ++i) buf.add(contacts[i]);
  PatchManifold out;
  reduceFeatures(buf, scale, out);
  return out;
}

void countCandidates(const PosedCore& a_in, const PosedCore& b_in, double margin_m, CandidateCounts& counts) {
  const double reach = a_in.r_s + b_in.r_s + margin_m;
  if (grainsApart(a_in, b_in, reach, &counts)) return;
  const WithFaceArrays pa(a_in), pb(b_in);
  const PosedCore &a = pa.core(), &b = pb.core();
  CullCodes codes;
  codes.compute(a, b, reach);
  facePatchImpl(a, b, codes, margin_m, &counts, nullptr, nullptr);
  gatherFeatures(a, b, codes, margin_m, &counts, nullptr);
}

}  // namespace runout::engine

// Contact manifold of two sphero-polyhedra for the `patch` contact law (issue 11; method and formulas in
// docs/patch-contacts.md): one face-face patch by clipping two nearly parallel, opposed faces, reduced to at
// most four points that reproduce the force and the tilting moment of the patch; where no face pair touches,
// the touching vertex-face and edge-edge contacts reduced to at most four points. Weights sum to one per
// grain pair, so the pair's stiffness does not grow with the number of touching features (the MechSys
// feature sum of docs/engine.md section 4 is the reference this replaces).
//
// Pure functions of two posed cores: no state, no heap allocation per call (every buffer is a fixed-size
// std::array on the stack, sized by the bounds below, which makePatchShape enforces once per shape).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "engine/base/math.h"
#include "engine/shape/polyhedron.h"

namespace runout::engine {

/// Most vertices a core may have (the per-vertex cull masks live in stack arrays of this size). Voronoi
/// cores of docs/grains.md have about 27 on average and well under 100.
inline constexpr int kPatchMaxVerts = 128;
/// Most faces a core may have: one bit per face of the other grain in a vertex's 64-bit outcode.
inline constexpr int kPatchMaxFaces = 64;
/// Most vertices of one face; the clipped polygon of two faces has at most twice this plus one.
inline constexpr int kPatchMaxFaceVerts = 32;
/// Capacity of the clipped-polygon buffer: the intersection of two convex n-gons has at most 2n vertices, and
/// each of the two half-plane clips after it (overlap >= 0, core gap >= 0) adds at most one.
inline constexpr int kPatchMaxPolygon = 2 * kPatchMaxFaceVerts + 2;
/// Capacity of the touching feature contacts gathered by the fallback before reduction; past it the
/// shallowest is replaced (a grain pair of Voronoi cores touches at up to 31 feature pairs, docs/engine.md
/// 12).
inline constexpr int kPatchMaxFeatureContacts = 64;
/// Points of a manifold (Jolt and Bullet reduce to four as well: the fewest that resist tilting about both
/// in-plane axes).
inline constexpr int kManifoldMaxPoints = 4;

/// Two faces are candidates for a patch when the angle between one's outward normal and the other's inward
/// normal is below this [rad] (5 degrees): -n_a . n_b >= cos(kPatchAngleTol). Overlaps are measured along the
/// bisector normal, which differs from either face's own normal by half the angle, so the measured overlap
/// is within 1 - cos(2.5 deg) = 0.1 % of the penetration normal to either face.
inline constexpr double kPatchAngleTol = 5.0 * kPi / 180.0;

/// A face-face patch touches where the core faces are less than (r_a + r_b) / cos(angle / 2) apart along the
/// bisector (docs/patch-contacts.md 1), so its cores can be up to this factor of r_a + r_b apart: 1 /
/// cos(kPatchAngleTol / 2) = 1.00095. Skips that bound the core distance (the Verlet list's d0) must use
/// it; the feature contacts touch below r_a + r_b.
inline const double kPatchReachFactor = 1.0 / std::cos(0.5 * kPatchAngleTol);

/// Share of the face-face manifold in the hand-over to the feature manifold, by the angle between the two
/// faces [rad]: 1 up to kPatchAngleTol / 2, falling linearly to 0 at kPatchAngleTol. A law that applies
/// beta (patch) + (1 - beta) (features) is continuous where the patch appears or vanishes by angle; without
/// it the normal force of an edge-led tilted face jumps by up to 2x at the tolerance (docs/patch-contacts.md
/// 4).
inline double patchBlendWeight(double face_angle_rad) {
  const double lo = 0.5 * kPatchAngleTol;
  if (face_angle_rad <= lo) return 1.0;
  if (face_angle_rad >= kPatchAngleTol) return 0.0;
  return (kPatchAngleTol - face_angle_rad) / (kPatchAngleTol - lo);
}

/// A local vertex index of a core: kPatchMaxVerts = 128 fits a byte (a quarter of an int's bytes in the
/// face rings and edges, ~480 B a Voronoi grain, docs/engine.md 17).
using PatchVertIndex = std::uint8_t;
static_assert(kPatchMaxVerts <= 256, "PatchVertIndex must hold every local vertex index");

/// A core in its body frame, flattened for the patch routines: views of arrays owned elsewhere (a
/// PatchShapeData, or the engine's flat arrays shared with its ShapeTable, contact/patch_contacts.h).
/// Read only.
struct PatchShape {
  std::span<const Vec3> vert;       ///< (nvert) body frame [m]; origin = the grain centre
  std::span<const int> face_begin;  ///< (nface + 1) offsets into face_vert (need not start at 0)
  /// CCW rings seen from outside, local vertex indices; indexed by face_begin, so it may be a view of a
  /// larger array holding the rings of other cores around this one's.
  std::span<const PatchVertIndex> face_vert;
  std::span<const Vec3> face_normal;    ///< (nface) unit outward normals (Newell), body frame
  std::span<const double> face_radius;  ///< (nface) largest |vertex - bodyFaceCenter| of the face [m]
  std::span<const std::array<PatchVertIndex, 2>> edge;  ///< (nedge) local vertex pairs, each edge once
  std::span<const double> edge_radius;                  ///< (nedge) half length [m]
  double reach = 0.0;  ///< largest |vertex| [m]: a ball about the centre that holds the core
  /// Face f's centre, body frame [m]: the mean of its ring's vertices, summed in ring order and divided by
  /// their count as makePatchShape does for face_radius, so the same bits. Rejected: an array of them (24 B
  /// a face, ~340 B a Voronoi grain); a centre is posed only where a test reads it (PosedCore::faceCenter),
  /// ~20 instructions more (docs/engine.md 17).
  Vec3 bodyFaceCenter(int f) const {
    Vec3 mean = Vec3::Zero();
    const int k0 = face_begin[f], k1 = face_begin[f + 1];
    for (int k = k0; k < k1; ++k) mean += vert[face_vert[k]];
    mean /= k1 - k0;
    return mean;
  }
};

/// The arrays of one PatchShape, owning (makePatchShape; tests and benchmarks). Converts to the view,
/// which stays valid while this object lives (copies and moves re-point theirs).
class PatchShapeData {
 public:
  std::vector<Vec3> vert;
  std::vector<int> face_begin;  ///< from 0
  std::vector<PatchVertIndex> face_vert;
  std::vector<Vec3> face_normal;
  std::vector<double> face_radius;
  std::vector<std::array<PatchVertIndex, 2>> edge;
  std::vector<double> edge_radius;
  double reach = 0.0;

  PatchShapeData() = default;
  PatchShapeData(const PatchShapeData& o) { *this = o; }
  PatchShapeData(PatchShapeData&& o) noexcept { *this = std::move(o); }
  PatchShapeData& operator=(const PatchShapeData& o);
  PatchShapeData& operator=(PatchShapeData&& o) noexcept;

  /// The view of the arrays above (bind() after editing them by hand).
  const PatchShape& view() const { return view_; }
  operator const PatchShape&() const { return view_; }  // NOLINT: a shape is used where its view is
  void bind();

 private:
  PatchShape view_;
};

/// PatchShapeData of a core given in its body frame, or an error naming the bound it breaks (more than
/// kPatchMaxVerts vertices, kPatchMaxFaces faces or kPatchMaxFaceVerts vertices on a face, or a face with
/// fewer than 3).
struct PatchShapeResult {
  std::optional<PatchShapeData> shape;  ///< set on success
  std::string error;                    ///< empty on success
};
/// Flattens `core_body` (vertex and face order kept, so world arrays of the engine's ShapeTable built from
/// the same core index alike); edges in increasing (low, high) vertex order.
PatchShapeResult makePatchShape(const ConvexPolyhedron& core_body);

/// A posed core: the shape plus its world-frame vertices, normals and face centres. The pointers address
/// caller-owned arrays (the engine keeps world vertices and normals per grain already) indexed like the
/// shape's. Not owning. From the engine's arrays: vert = vert_world + (grain's first vertex), face_normal =
/// normal_world + (grain's first face), when the PatchShape came from the same body-frame core (edge
/// midpoints are taken from the vertices). The face normals and centres may be world arrays too, or be
/// posed from the body frame when read (face_normal, face_center null, `rot` set): the engine's way under
/// the patch law, which holds no world array of them (faceNormal, faceCenter; the searches that scan every
/// face pose them all once, on the stack).
struct PosedCore {
  const PatchShape* shape = nullptr;  ///< the body-frame shape (topology, radii, reach)
  const Vec3* vert = nullptr;         ///< (nvert) world frame [m]
  const Vec3* face_normal = nullptr;  ///< (nface) world frame, unit; null: posed by faceNormal from `rot`
  const Vec3* face_center = nullptr;  ///< (nface) world frame [m]; null: posed by faceCenter from `rot`
  const Mat3* rot = nullptr;          ///< body -> world rotation, where face_normal or face_center is null
  Vec3 center = Vec3::Zero();         ///< world position of the body origin [m]
  double r_s = 0.0;                   ///< sphero-radius [m]
  /// Face f's centre in the world frame [m]: face_center[f], or center + rot * (body centre), the
  /// expression the world array is filled by (PatchContacts, poseGrain), so the same bits either way.
  Vec3 faceCenter(int f) const {
    if (face_center) return face_center[f];
    return center + *rot * shape->bodyFaceCenter(f);
  }
  /// Face f's outward unit normal in the world frame: face_normal[f], or rot * (body normal), the
  /// expression of the engine's world normals (updateGrainGeometry), so the same bits either way.
  Vec3 faceNormal(int f) const {
    if (face_normal) return face_normal[f];
    return *rot * shape->face_normal[f];
  }
};

/// World-frame arrays of one pose, owning; for tests, benchmarks and callers without world arrays of their
/// own. world point = x + q * body point.
struct PosedGrain {
  const PatchShape* shape = nullptr;                 ///< the posed shape (not owned)
  std::vector<Vec3> vert, face_normal, face_center;  ///< world frame, as in PosedCore
  Vec3 x = Vec3::Zero();                             ///< [m]
  double r_s = 0.0;                                  ///< [m]
  /// The non-owning view of these arrays (valid while this object lives and is not resized).
  PosedCore view() const;
};
/// Poses `shape` at position x [m] and orientation q (body -> world), sphero-radius r_s [m].
PosedGrain poseGrain(const PatchShape& shape, const Vec3& x, const Quat& q, double r_s);

/// Which rule produced a manifold.
enum class ManifoldKind : std::uint8_t {
  kNone,      ///< no contact: the dilated cores do not overlap
  kFaceFace,  ///< one patch from two clipped faces
  kFeatures,  ///< vertex-face and edge-edge contacts (no face pair touches)
};

/// One point of a manifold. The pair's normal force under the patch law is sum_i k_n weight_i overlap_i
/// along normal_i (docs/patch-contacts.md 3).
struct ManifoldPoint {
  Vec3 point = Vec3::Zero();    ///< contact point, midway between the two dilated surfaces [m]
  Vec3 normal = Vec3::UnitZ();  ///< unit, from A to B
  double overlap = 0.0;         ///< penetration of the dilated surfaces at the point, >= 0 [m]
  double weight = 0.0;          ///< share of the pair's stiffness, >= 0; the weights of a manifold sum to 1
  /// The point's share of the zero-line pull of a face patch cut by the no-tension clip [m], signed, < 0
  /// pulls: the law adds k_n * tension along normal to the point's spring (docs/patch-contacts.md 11). The
  /// four shares sum to -t and their first moment about the centroid is -t (x_0 - c), i.e. a pull k_n t at
  /// the midpoint x_0 of the patch's edge on the line overlap = 0. 0 for feature contacts and uncut patches.
  double tension = 0.0;
};

/// The contact of one grain pair.
struct PatchManifold {
  ManifoldKind kind = ManifoldKind::kNone;
  int count = 0;                                           ///< points used, 0..kManifoldMaxPoints
  std::array<ManifoldPoint, kManifoldMaxPoints> points{};  ///< the first `count` are valid
  Vec3 normal = Vec3::UnitZ();  ///< pair normal A -> B: the faces' bisector (kFaceFace) or the
                                ///< overlap-weighted mean of the points' normals (kFeatures)
  Vec3 centroid =
      Vec3::Zero();           ///< area centroid of the patch (kFaceFace), weighted mean point (kFeatures) [m]
  double area = 0.0;          ///< patch area where the dilated faces overlap [m^2]; 0 for kFeatures
  double mean_overlap = 0.0;  ///< sum_i weight_i overlap_i [m]: the patch's area-mean overlap for kFaceFace
  int face_a = -1;            ///< A's face of the patch (kFaceFace), else -1
  int face_b = -1;            ///< B's face of the patch (kFaceFace), else -1
  double face_angle_rad =
      0.0;  ///< angle between A's face normal and B's inward face normal (kFaceFace) [rad]
};

/// The clipped patch polygon of a face-face manifold, for tests and visualisation: CCW about the pair normal.
struct PatchPolygon {
  int count = 0;                                   ///< vertices used
  std::array<Vec3, kPatchMaxPolygon> vert{};       ///< midway between the dilated faces [m]
  std::array<double, kPatchMaxPolygon> overlap{};  ///< penetration at each vertex [m], >= 0
};

/// How many candidates each cull level let through (summed over calls). The benchmark of
/// docs/patch-contacts.md 5 reads them; the contact path fills them when given a non-null pointer.
struct CandidateCounts {
  long long grain_pairs = 0;       ///< grain pairs seen
  long long grain_rejected = 0;    ///< rejected by the bounding balls of the two grains
  long long vf_total = 0;          ///< vertex-face pairs, both directions (V_a F_b + F_a V_b)
  long long vf_after_outcode = 0;  ///< vertex inside the other core's face slabs (outcode 0)
  long long vf_after_plane = 0;    ///< |distance to the face's plane| below the reach
  long long vf_after_sphere = 0;   ///< vertex within the face's bounding ball plus the reach
  long long vf_touching = 0;       ///< exact closest-point distance below the reach
  long long ee_total = 0;          ///< edge-edge pairs E_a E_b
  long long ee_after_outcode = 0;  ///< neither edge wholly in front of one of the other core's face slabs
  long long ee_after_sphere = 0;   ///< edge bounding balls within the reach
  long long ee_touching = 0;       ///< exact closest-point distance below the reach
  long long ff_total = 0;          ///< face pairs F_a F_b
  long long ff_after_outcode = 0;  ///< neither face wholly in front of one of the other core's face slabs
  long long ff_after_normal = 0;   ///< opposed within kPatchAngleTol
  long long ff_after_sphere = 0;   ///< face bounding balls within the reach
  long long ff_patch = 0;          ///< clipped polygon of positive area
};

/// A plane that separates the dilated cores of a grain pair, so the pair does not touch
/// (docs/patch-contacts.md 4, "Temporal coherence"). The contact loop keeps the one found for a pair and
/// tests it first next step. Either a face plane of one core with every vertex of the other at least the
/// contact reach r_a + r_b in front of it (the outcode test of section 5 for one face), or a world axis
/// along which B's vertices lie at least kPatchReachFactor (r_a + r_b) beyond A's (then no feature pair is
/// within r_a + r_b and no face pair within the reach of a patch: the full search would find nothing).
struct SeparatingPlane {
  int side = -1;  ///< 0: a face of A (B's vertices in front of it); 1: a face of B; 2: `axis`; -1: none
  int face = -1;  ///< the face, local to its core (side 0, 1)
  Vec3 axis = Vec3::Zero();  ///< unit, A -> B (side 2)
};

/// True when `s` (side >= 0) still separates A and B as described there. At most one dot product per
/// vertex of each core, stopping at the first vertex of the other core that fails.
bool separatedByPlane(const PosedCore& a, const PosedCore& b, const SeparatingPlane& s);

/// The contact manifold of A and B: the face-face patch of largest overlap volume (area times mean overlap)
/// when a face pair touches, else the feature contacts, else kNone. Swapping A and B gives the same points,
/// overlaps and weights with opposite normals (up to round-off in which points a reduction picks on exact
/// ties, docs/patch-contacts.md 2). `separating`, when non-null and the manifold is kNone, is set to a
/// separating plane: a face plane when the outcodes found one, else the axis between the closest points of
/// the cores' features within 2 (r_a + r_b) (or the line of centres) where it separates them by the
/// reach of a patch; else to none. `blend_features`, when non-null and the manifold is a face patch in the
/// blend zone (patchBlendWeight(face_angle_rad) < 1), is set to featureManifold(a, b), from the outcodes of
/// this call (the same result, without a second cull); else left as it is.
PatchManifold computePatchManifold(const PosedCore& a, const PosedCore& b, CandidateCounts* counts = nullptr,
                                   PatchPolygon* polygon = nullptr, SeparatingPlane* separating = nullptr,
                                   PatchManifold* blend_features = nullptr);

/// Only the face-face rule: true and `out` set when a face pair touches with positive patch area.
bool faceFacePatch(const PosedCore& a, const PosedCore& b, PatchManifold& out,
                   CandidateCounts* counts = nullptr, PatchPolygon* polygon = nullptr);

/// The face-face rule for one given face pair (fa of A, fb of B), without the search or the culls: true and
/// `out` set when the two faces are opposed within kPatchAngleTol and their clipped patch has positive area
/// and overlap volume. The contact loop tries the pair of the previous step first (temporal coherence).
bool faceFacePatchOf(const PosedCore& a, int fa, const PosedCore& b, int fb, PatchManifold& out);

/// faceFacePatchOf restricted to patches at full blend weight (face angle at most kPatchAngleTol / 2, so
/// patchBlendWeight = 1): true exactly when faceFacePatchOf is true and patchBlendWeight(face_angle_rad) >=
/// 1, with the same points, normal, centroid, area and overlaps. The angle is tested before the clip and
/// measured (atan2) only near the limit; `out.face_angle_rad` is that angle near the limit and 0 well below
/// it (the weight is 1 either way, which is all the contact loop's cached path reads).
bool fullWeightFacePatchOf(const PosedCore& a, int fa, const PosedCore& b, int fb, PatchManifold& out);

/// Only the fallback: the touching vertex-face, face-vertex and edge-edge contacts reduced to at most four
/// points with overlap-proportional weights. kNone when none touches.
PatchManifold featureManifold(const PosedCore& a, const PosedCore& b, CandidateCounts* counts = nullptr);

/// The face-plane patch of A against a wall plane (docs/patch-contacts.md 6, "Walls"): the plane is the set
/// gap(p) = offset_m - n . p = 0, `n` the unit normal from the grain into the wall, and A lies on the side
/// gap > 0. Of A's faces within kPatchAngleTol of facing the plane (n_f . n >= cos tol), the one of largest
/// overlap volume gives the patch: its polygon projected onto the plane, clipped to overlap >= 0, with the
/// overlap field delta(p) = r_s - gap(core face at p) (equal to the vertex rule's r_s - gap at each vertex)
/// and the four points of section 2. True and `out` set (kind kFaceFace, face_b = -1, normal n) when a face
/// touches with positive patch area.
bool facePlanePatch(const PosedCore& a, const Vec3& n, double offset_m, PatchManifold& out);

/// One touching point contact (a wall vertex, a feature pair): no default values, so a stack array of
/// kPatchMaxVerts of them costs nothing until filled.
struct PointContact {
  Vec3 point;      ///< contact point [m]
  Vec3 normal;     ///< unit, from A to B (grain into wall)
  double overlap;  ///< > 0 [m]
};

/// Reduces point contacts (point, normal, overlap > 0 each) to at most four with
/// overlap-proportional weights, by the fallback's rule (section 4; past kPatchMaxFeatureContacts the
/// shallowest are dropped). `scale` [m]: a length of the grains, for the collinearity tolerances. kNone when
/// n = 0. The wall manifolds of vertex contacts use it.
PatchManifold reducePointContacts(const PointContact* contacts, int n, double scale);

/// Runs every cull level with the reach r_a + r_b + margin_m and counts the feature pairs that pass each and
/// whose exact distance is below that reach (no manifold is built). margin_m = 0 is the contact test, the
/// skin the Verlet-list build.
void countCandidates(const PosedCore& a, const PosedCore& b, double margin_m, CandidateCounts& counts);

}  // namespace runout::engine

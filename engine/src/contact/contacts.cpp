// Contact forces of one step (Solver::sphereContacts, polyContacts, sphereWalls, polyWalls). Each
// touching feature pair is one Hookean contact with its own tangential history (PHYSICS.md 3); the
// force of a grain pair is the plain sum over its touching feature pairs (MechSys' rule), with the
// damping of each spring normalised by the number touching at once (Solver::gnFor).
#include <cmath>
#include <sstream>
#include <string>

#include "engine/collision/feature_pair.h"
#include "engine/world/solver.h"

namespace runout::engine {
namespace {

constexpr char kOverlapHint[] =
    "overlap beyond the allowed fraction of the sphero-radii (time step too large, stiffness too low for "
    "the load, or grains too fast: lower dt_safety, raise k_n_N_m or sphero_radius_rel)";
constexpr char kFloorOverlapHint[] =
    "overlap with the floor beyond the limit (impact too fast for the contact stiffness, or the time step "
    "too large: raise k_n_N_m, lower dt_safety)";
constexpr char kTubeOverlapHint[] =
    "overlap with the tube beyond the limit (pressed too hard for the contact stiffness, or the time step "
    "too large: raise k_n_N_m, lower dt_safety)";

// A failed overlap says more than the hint: how deep, how fast, and about which stiffness would have held
// it. An undamped contact stores the impact energy 1/2 m_eff v_n^2 + 1/2 k_n delta^2 (the state now) as
// 1/2 k delta_max^2, so k_n >= (m_eff v_n^2 + k_n delta^2) / limit^2 keeps delta_max within the limit.
std::string overlapMessage(const char* hint, double overlap, double limit, double v_n, double m_eff,
                           double k_n) {
  std::ostringstream os;
  os.precision(3);
  os << hint << "; overlap " << overlap << " m against an allowed " << limit << " m, normal approach speed "
     << std::max(0.0, v_n) << " m/s";
  const double k = (m_eff * std::max(0.0, v_n) * v_n + k_n * overlap * overlap) / (limit * limit);
  if (k > k_n) os << ": about k_n_N_m >= " << k << " (now " << k_n << ") would hold it";
  return os.str();
}

}  // namespace

void Solver::grainContacts() {
  const int rec = (params_.track_energy ? kRecordEnergy : 0) | (capture_ ? kRecordContacts : 0);
  const bool sphere = w_.shape == GrainShape::kSphere;
  switch (rec) {
    case 0:
      sphere ? sphereContacts<0>() : polyContacts<0>();
      break;
    case 1:
      sphere ? sphereContacts<1>() : polyContacts<1>();
      break;
    case 2:
      sphere ? sphereContacts<2>() : polyContacts<2>();
      break;
    default:
      sphere ? sphereContacts<3>() : polyContacts<3>();
      break;
  }
}

void Solver::wallContacts() {
  const int rec = (params_.track_energy ? kRecordEnergy : 0) | (capture_ ? kRecordContacts : 0);
  const bool sphere = w_.shape == GrainShape::kSphere;
  switch (rec) {
    case 0:
      sphere ? sphereWalls<0>() : polyWalls<0>();
      break;
    case 1:
      sphere ? sphereWalls<1>() : polyWalls<1>();
      break;
    case 2:
      sphere ? sphereWalls<2>() : polyWalls<2>();
      break;
    default:
      sphere ? sphereWalls<3>() : polyWalls<3>();
      break;
  }
}

template <int kRecord>
void Solver::sphereContacts() {
  const double dt = params_.dt_s;
  const ContactMaterial& m = params_.grain_grain;
  const double two_zeta_sqrt_k = 2.0 * zeta_gg_ * std::sqrt(m.k_n);
  const bool rolling = m.mu_roll > 0.0;
  const double max_rel = params_.max_overlap_rel * 0.5;  // spheres: of r_A + r_B, half the polyhedral limit
  std::int64_t active = 0;
  for (GrainPair& p : pairs_) {
    const int a = p.a, b = p.b;
    if (bothAsleep(a, b)) continue;  // frozen together: the spring keeps its state
    const Vec3 d = w_.x[b] - w_.x[a];
    const double r_sum = w_.radius[a] + w_.radius[b];
    const double d2 = d.squaredNorm();
    if (d2 >= r_sum * r_sum) {
      if (p.touching) {
        p.xi.setZero();
        p.roll.setZero();
        p.touching = false;
      }
      continue;
    }
    const bool first = !p.touching;
    p.touching = true;
    ++active;
    wakeIfPushed(a, b);
    const double dist = std::sqrt(d2);
    ContactGeom g;
    g.n = d / dist;
    g.overlap = r_sum - dist;
    if (g.overlap > max_rel * r_sum) {
      const double m_eff = w_.mass[a] * w_.mass[b] / (w_.mass[a] + w_.mass[b]);
      fail(a, b,
           overlapMessage(kOverlapHint, g.overlap, max_rel * r_sum, -(w_.v[b] - w_.v[a]).dot(g.n), m_eff,
                          m.k_n));
      return;
    }
    g.point = w_.x[a] + g.n * (w_.radius[a] - 0.5 * g.overlap);
    const Vec3 ra = g.point - w_.x[a];
    const Vec3 rb = g.point - w_.x[b];
    const Vec3 vrel = (w_.v[b] + w_.omega[b].cross(rb)) - (w_.v[a] + w_.omega[a].cross(ra));
    double fn = 0.0;
    const Vec3 f = evalContact(g, m, two_zeta_sqrt_k * p.sqrt_m_eff, vrel, dt, first, p.xi, fn);
    w_.force[b] += f;
    w_.force[a] -= f;
    w_.torque[b] += rb.cross(f);
    w_.torque[a] -= ra.cross(f);
    if constexpr ((kRecord & kRecordEnergy) != 0) {
      // Dashpot: the normal force less the spring (under the no-tension cut-off it cancels the spring).
      const Vec3 fd = (fn - m.k_n * g.overlap) * g.n;
      const Vec3 ft = f - fn * g.n;
      e_fd_[b] += fd;  // no dashpot torque: the lever arms of a sphere contact are along n
      e_fd_[a] -= fd;
      e_ft_[b] += ft;
      e_ft_[a] -= ft;
      e_tt_[b] += rb.cross(ft);
      e_tt_[a] -= ra.cross(ft);
    }
    if constexpr ((kRecord & kRecordContacts) != 0) capture_->push_back({a, b, g.point, -f, g.overlap});
    if (rolling) {
      const double r_eff = w_.radius[a] * w_.radius[b] / r_sum;
      const Vec3 mr = evalRolling(g.n, m.k_t, m.mu_roll, r_eff, fn, w_.omega[a] - w_.omega[b], dt, p.roll);
      w_.torque[a] += mr;
      w_.torque[b] -= mr;
      if constexpr ((kRecord & kRecordEnergy) != 0) {
        e_tr_[a] += mr;
        e_tr_[b] -= mr;
      }
    }
  }
  stats_.active_contacts = active;
  stats_.max_springs_per_pair = active > 0 ? 1 : 0;
}

template <int kRecord>
void Solver::polyContacts() {
  const double dt = params_.dt_s;
  const ContactMaterial& m = params_.grain_grain;
  const ShapeTable& s = w_.shapes;
  const std::vector<Vec3>& vw = w_.vert_world;
  std::int64_t active = 0;
  std::int64_t max_springs = 0;
  std::int64_t evals = 0;
  for (GrainPair& p : pairs_) {
    const int a = p.a, b = p.b;
    if (bothAsleep(a, b)) continue;  // frozen together: the springs keep their state
    const double r_sum = w_.radius[a] + w_.radius[b];
    // Features d0 apart at the rebuild are now at least d0 - |dx_a - dx_b| - rot_a - rot_b apart: the
    // relative motion bounds the change, so a column falling as a block does not widen the window.
    const double slack = r_sum + (dx_[a] - dx_[b]).norm() + rot_[a] + rot_[b];
    if (!p.touching && p.d0_min >= slack) continue;
    // Pass 1: closest points of every listed feature pair that may touch; count the touching ones.
    touch_.clear();
    const double r2 = r_sum * r_sum;
    for (int f = p.begin; f < p.end; ++f) {
      if (feat_d0_[f] >= slack) {
        if (feat_touch_[f]) {
          features_[f].xi.setZero();
          feat_touch_[f] = 0;
        }
        continue;
      }
      const auto [fa, fb] = feat_ref_[f];
      ++evals;
      Vec3 ca, cb;
      const bool may_touch =
          featureClosestPoints(s, vw.data(), w_.normal_world.data(), feat_type_[f], fa, fb, r_sum, ca, cb);
      if (!may_touch) {
        if (feat_touch_[f]) {
          features_[f].xi.setZero();
          feat_touch_[f] = 0;
        }
        continue;
      }
      const double d2 = (cb - ca).squaredNorm();
      if (d2 < r2) {
        touch_.push_back({f, ca, cb, d2, feat_touch_[f] == 0});
        feat_touch_[f] = 1;
      } else if (feat_touch_[f]) {
        features_[f].xi.setZero();
        feat_touch_[f] = 0;
      }
    }
    const int springs = static_cast<int>(touch_.size());
    p.touching = springs > 0;
    if (springs == 0) continue;
    wakeIfPushed(a, b);
    active += springs;
    max_springs = std::max<std::int64_t>(max_springs, springs);
    // Pass 2: forces.
    const double m_eff = w_.mass[a] * w_.mass[b] / (w_.mass[a] + w_.mass[b]);
    const double g_n = gnFor(m, m_eff, springs);
    Vec3 fa_sum = Vec3::Zero(), ta_sum = Vec3::Zero(), fb_sum = Vec3::Zero(), tb_sum = Vec3::Zero();
    [[maybe_unused]] Vec3 fd_b = Vec3::Zero(), td_a = Vec3::Zero(), td_b = Vec3::Zero();
    [[maybe_unused]] Vec3 ft_b = Vec3::Zero(), tt_a = Vec3::Zero(), tt_b = Vec3::Zero();
    for (const Touch& t : touch_) {
      const double dist = std::sqrt(t.dist2);
      if (dist < 1e-9 * r_sum) {
        fail(a, b,
             "the cores touch (overlap reached the sum of the sphero-radii): time step too large "
             "or stiffness too low");
        return;
      }
      ContactGeom g;
      g.n = (t.cb - t.ca) / dist;
      g.overlap = r_sum - dist;
      if (g.overlap > params_.max_overlap_rel * r_sum) {
        const double m_eff = w_.mass[a] * w_.mass[b] / (w_.mass[a] + w_.mass[b]);
        const Vec3 p = t.ca + g.n * w_.radius[a];
        const Vec3 vr =
            (w_.v[b] + w_.omega[b].cross(p - w_.x[b])) - (w_.v[a] + w_.omega[a].cross(p - w_.x[a]));
        fail(a, b,
             overlapMessage(kOverlapHint, g.overlap, params_.max_overlap_rel * r_sum, -vr.dot(g.n), m_eff,
                            m.k_n));
        return;
      }
      g.point = t.ca + g.n * (w_.radius[a] - 0.5 * g.overlap);
      const Vec3 ra = g.point - w_.x[a];
      const Vec3 rb = g.point - w_.x[b];
      const Vec3 vrel = (w_.v[b] + w_.omega[b].cross(rb)) - (w_.v[a] + w_.omega[a].cross(ra));
      double fn = 0.0;
      const Vec3 f = evalContact(g, m, g_n, vrel, dt, t.first, features_[t.feature].xi, fn);
      fb_sum += f;
      tb_sum += rb.cross(f);
      fa_sum -= f;
      ta_sum -= ra.cross(f);
      if constexpr ((kRecord & kRecordEnergy) != 0) {
        const Vec3 fd = (fn - m.k_n * g.overlap) * g.n;  // dashpot: normal force less the spring
        const Vec3 ft = f - fn * g.n;
        fd_b += fd;
        td_b += rb.cross(fd);
        td_a -= ra.cross(fd);
        ft_b += ft;
        tt_b += rb.cross(ft);
        tt_a -= ra.cross(ft);
      }
      if constexpr ((kRecord & kRecordContacts) != 0) capture_->push_back({a, b, g.point, -f, g.overlap});
    }
    w_.force[a] += fa_sum;
    w_.torque[a] += ta_sum;
    w_.force[b] += fb_sum;
    w_.torque[b] += tb_sum;
    if constexpr ((kRecord & kRecordEnergy) != 0) {
      e_fd_[a] -= fd_b;
      e_fd_[b] += fd_b;
      e_td_[a] += td_a;
      e_td_[b] += td_b;
      e_ft_[a] -= ft_b;
      e_ft_[b] += ft_b;
      e_tt_[a] += tt_a;
      e_tt_[b] += tt_b;
    }
  }
  stats_.active_contacts = active;
  stats_.max_springs_per_pair = max_springs;
  stats_.feature_evals += evals;
}

template <int kRecord>
void Solver::sphereWalls() {
  const int n = w_.size();
  const bool skipAsleep = sleeping_ && (kRecord & kRecordContacts) == 0;
  const double dt = params_.dt_s;
  for (int pass = 0; pass < 2; ++pass) {
    const bool floor = pass == 0;
    if (floor ? !params_.floor : !tube_) continue;
    const ContactMaterial& m = floor ? params_.grain_floor : params_.grain_tube;
    const double zeta = floor ? zeta_gf_ : zeta_gt_;
    std::vector<Vec3>& xis = floor ? floor_xi_ : tube_xi_;
    std::vector<Vec3>& rolls = floor ? floor_roll_ : tube_roll_;
    std::vector<std::uint8_t>& touching = floor ? floor_touch_ : tube_touch_;
    for (int i = 0; i < n; ++i) {
      if (skipAsleep && asleep_[i]) continue;  // frozen on the wall: the spring keeps its state
      const double r = w_.radius[i];
      ContactGeom g;
      double gap;
      if (floor) {
        gap = w_.x[i].z();
        g.n = Vec3(0, 0, -1);
      } else {
        const double rho = std::hypot(w_.x[i].x(), w_.x[i].y());
        gap = params_.tube_radius_m - rho;
        g.n = rho > 0.0 ? Vec3(w_.x[i].x() / rho, w_.x[i].y() / rho, 0.0) : Vec3(1, 0, 0);
      }
      if (gap >= r) {
        if (touching[i]) {
          xis[i].setZero();
          rolls[i].setZero();
          touching[i] = 0;
        }
        continue;
      }
      const bool first = touching[i] == 0;
      touching[i] = 1;
      g.overlap = r - gap;
      if (g.overlap > params_.max_overlap_rel * r) {
        fail(i, -1,
             overlapMessage(floor ? kFloorOverlapHint : kTubeOverlapHint, g.overlap,
                            params_.max_overlap_rel * r, w_.v[i].dot(g.n), w_.mass[i], m.k_n));
        return;
      }
      g.point = w_.x[i] + g.n * (r - 0.5 * g.overlap);
      const Vec3 ra = g.point - w_.x[i];
      const Vec3 vrel = -(w_.v[i] + w_.omega[i].cross(ra));  // wall (B) relative to grain (A)
      double fn = 0.0;
      const Vec3 f =
          evalContact(g, m, 2.0 * zeta * std::sqrt(m.k_n * w_.mass[i]), vrel, dt, first, xis[i], fn);
      w_.force[i] -= f;
      w_.torque[i] -= ra.cross(f);
      if constexpr ((kRecord & kRecordEnergy) != 0) {
        const Vec3 fd = (fn - m.k_n * g.overlap) * g.n;
        const Vec3 ft = f - fn * g.n;
        e_fd_[i] -= fd;  // no dashpot torque: the lever arm is along n
        e_ft_[i] -= ft;
        e_tt_[i] -= ra.cross(ft);
      }
      if constexpr ((kRecord & kRecordContacts) != 0)
        capture_->push_back({i, floor ? kContactFloor : kContactTube, g.point, -f, g.overlap});
      if (m.mu_roll > 0.0) {
        const Vec3 mr = evalRolling(g.n, m.k_t, m.mu_roll, r, fn, w_.omega[i], dt, rolls[i]);
        w_.torque[i] += mr;
        if constexpr ((kRecord & kRecordEnergy) != 0) e_tr_[i] += mr;
      }
    }
  }
}

template <int kRecord>
void Solver::polyWalls() {
  const int n = w_.size();
  const bool skipAsleep = sleeping_ && (kRecord & kRecordContacts) == 0;
  const double dt = params_.dt_s;
  const double margin = params_.skin_m;
  const ShapeTable& s = w_.shapes;
  const std::vector<Vec3>& vw = w_.vert_world;
  for (int pass = 0; pass < 2; ++pass) {
    const bool floor = pass == 0;
    if (floor ? !params_.floor : !tube_) continue;
    const ContactMaterial& m = floor ? params_.grain_floor : params_.grain_tube;
    const double zeta = floor ? zeta_gf_ : zeta_gt_;
    std::vector<Vec3>& xis = floor ? floor_xi_ : tube_xi_;
    std::vector<std::uint8_t>& touching = floor ? floor_touch_ : tube_touch_;
    const double R = params_.tube_radius_m;
    for (int i = 0; i < n; ++i) {
      if (skipAsleep && asleep_[i]) continue;  // frozen on the wall: the springs keep their state
      const double gap_c = floor ? w_.x[i].z() : R - std::hypot(w_.x[i].x(), w_.x[i].y());
      if (gap_c >= w_.bound_radius[i] + margin) continue;
      const double r = w_.radius[i];
      const int v0 = s.vert_begin[i], v1 = s.vert_begin[i + 1];
      // For a convex core against a plane or the inside of a cylinder the nearest core point is a
      // vertex (the gap is concave along any edge), so vertex contacts are exact; a face lying flat
      // gives one contact per vertex of that face.
      auto gapOf = [&](const Vec3& p) { return floor ? p.z() : R - std::hypot(p.x(), p.y()); };
      int springs = 0;
      for (int k = v0; k < v1; ++k) {
        if (gapOf(vw[k]) < r) {
          ++springs;
        } else if (touching[k]) {
          xis[k].setZero();
          touching[k] = 0;
        }
      }
      if (springs == 0) continue;
      const double wall_limit = params_.max_overlap_rel * (r + reach_[i]);
      const double g_n = 2.0 * zeta * std::sqrt(m.k_n * w_.mass[i] / springs);
      for (int k = v0; k < v1; ++k) {
        const double gap = gapOf(vw[k]);
        if (gap >= r) continue;
        ContactGeom g;
        if (floor) {
          g.n = Vec3(0, 0, -1);
        } else {
          const double rho = std::hypot(vw[k].x(), vw[k].y());
          g.n = Vec3(vw[k].x() / rho, vw[k].y() / rho, 0.0);
        }
        g.overlap = r - gap;
        // A plane or a cylinder keeps its normal however deep a vertex goes, so nothing flips when the
        // core itself crosses the wall (unlike a feature pair): the guard only catches a grain driven
        // into the wall by a fraction of its own size. Against r_s alone it would stop a sphero-cube
        // landing on a vertex at 0.7 m/s with the paper's k_n (test_extremes, FastGrains...).
        if (g.overlap > wall_limit) {
          const Vec3 vp = w_.v[i] + w_.omega[i].cross(vw[k] - w_.x[i]);
          fail(i, -1,
               overlapMessage(floor ? kFloorOverlapHint : kTubeOverlapHint, g.overlap, wall_limit,
                              vp.dot(g.n), w_.mass[i] / springs, m.k_n));
          return;
        }
        g.point = vw[k] + g.n * (r - 0.5 * g.overlap);
        const Vec3 ra = g.point - w_.x[i];
        const Vec3 vrel = -(w_.v[i] + w_.omega[i].cross(ra));
        double fn = 0.0;
        const Vec3 f = evalContact(g, m, g_n, vrel, dt, touching[k] == 0, xis[k], fn);
        touching[k] = 1;
        w_.force[i] -= f;
        w_.torque[i] -= ra.cross(f);
        if constexpr ((kRecord & kRecordEnergy) != 0) {
          const Vec3 fd = (fn - m.k_n * g.overlap) * g.n;
          const Vec3 ft = f - fn * g.n;
          e_fd_[i] -= fd;
          e_td_[i] -= ra.cross(fd);
          e_ft_[i] -= ft;
          e_tt_[i] -= ra.cross(ft);
        }
        if constexpr ((kRecord & kRecordContacts) != 0)
          capture_->push_back({i, floor ? kContactFloor : kContactTube, g.point, -f, g.overlap});
      }
    }
  }
}

double Solver::elasticEnergy() const {
  const std::array<double, 3> e = elasticParts();
  return e[0] + e[1] + e[2];
}

std::array<double, 3> Solver::elasticParts() const {
  std::array<double, 3> e{};  // normal, tangential, rolling
  const ContactMaterial& m = params_.grain_grain;
  auto spring = [&e](const ContactMaterial& mat, double overlap, const Vec3& xi) {
    e[0] += 0.5 * mat.k_n * overlap * overlap;
    e[1] += 0.5 * mat.k_t * xi.squaredNorm();
  };
  // The rolling history is kept while a sphere contact touches (reset when it separates).
  auto rolling = [&e](const ContactMaterial& mat, double r_eff, const Vec3& theta) {
    if (mat.mu_roll > 0.0) e[2] += 0.5 * mat.k_t * r_eff * r_eff * theta.squaredNorm();
  };
  const bool poly = w_.shape == GrainShape::kSpheroPolyhedron;
  const ShapeTable& s = w_.shapes;
  const std::vector<Vec3>& vw = w_.vert_world;
  for (const GrainPair& p : pairs_) {
    const double r_sum = w_.radius[p.a] + w_.radius[p.b];
    if (!poly) {
      const double dist = (w_.x[p.b] - w_.x[p.a]).norm();
      if (dist < r_sum) {
        spring(m, r_sum - dist, p.xi);
        rolling(m, w_.radius[p.a] * w_.radius[p.b] / r_sum, p.roll);
      }
      continue;
    }
    for (int f = p.begin; f < p.end; ++f) {
      const FeaturePair& fp = features_[f];
      Vec3 ca, cb;
      if (!featureClosestPoints(s, vw.data(), w_.normal_world.data(), feat_type_[f], fp.fa, fp.fb, r_sum, ca,
                                cb))
        continue;
      const double dist = (cb - ca).norm();
      if (dist < r_sum) spring(m, r_sum - dist, fp.xi);
    }
  }
  for (int pass = 0; pass < 2; ++pass) {
    const bool floor = pass == 0;
    if (floor ? !params_.floor : !tube_) continue;
    const ContactMaterial& mw = floor ? params_.grain_floor : params_.grain_tube;
    const std::vector<Vec3>& xis = floor ? floor_xi_ : tube_xi_;
    auto gapOf = [&](const Vec3& p) {
      return floor ? p.z() : params_.tube_radius_m - std::hypot(p.x(), p.y());
    };
    for (int i = 0; i < w_.size(); ++i) {
      const double r = w_.radius[i];
      if (!poly) {
        const double gap = gapOf(w_.x[i]);
        if (gap < r) {
          spring(mw, r - gap, xis[i]);
          rolling(mw, r, (floor ? floor_roll_ : tube_roll_)[i]);
        }
        continue;
      }
      for (int k = s.vert_begin[i]; k < s.vert_begin[i + 1]; ++k) {
        const double gap = gapOf(vw[k]);
        if (gap < r) spring(mw, r - gap, xis[k]);
      }
    }
  }
  return e;
}

}  // namespace runout::engine

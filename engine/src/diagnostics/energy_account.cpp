#include "diagnostics/energy_account.h"

#include "contact/law/law.h"
#include "narrow/feature_pair.h"

namespace runout::engine {

using Law = law::ContactLaw;

std::array<double, 3> dissipativePower(const World& w, const GrainEnergy& e) {
  std::array<double, 3> p{};
  if (e.fd.empty()) return p;  // not tracking
  for (int i = 0; i < w.size(); ++i) {
    const Vec3& v = w.v[i];
    const Vec3& om = w.omega[i];
    p[0] += e.fd[i].dot(v) + e.td[i].dot(om);
    p[1] += e.ft[i].dot(v) + e.tt[i].dot(om);
    p[2] += e.tr[i].dot(om);
  }
  return p;
}

std::array<double, 3> elasticParts(const World& w, const ContactStore& store, const WallContacts& walls,
                                   const ContactMaterial& m, const PatchContacts* patch) {
  std::array<double, 3> e{};  // normal, tangential, rolling
  if (patch && w.shape == GrainShape::kSpheroPolyhedron) {
    // The patch law keeps what the last evaluation stored (the configuration it was evaluated at is the
    // current one after a step or primeForces).
    for (double x : patch->pair_energy) e[0] += x;
    for (const PatchPair& p : store.patch_pairs)
      if (p.touching) e[1] += Law::tangentialEnergy(m, p.xi) + law::twistEnergy(p.twist, p.k_twist);
    for (int k = 0; k < 2; ++k) {
      if (!walls.present(k)) continue;
      for (double x : patch->wall_energy[k]) e[0] += x;
      const WallHistory& h = walls.history(k);
      for (int i = 0; i < w.size(); ++i)
        if (h.grain_touch[i])
          e[1] += Law::tangentialEnergy(walls.wall(k).material, h.grain_xi[i]) +
                  law::twistEnergy(h.grain_twist[i].theta, h.grain_twist[i].k);
    }
    return e;
  }
  auto spring = [&e](const ContactMaterial& mat, double overlap, const Vec3& xi) {
    law::ContactGeom g{Vec3::Zero(), overlap, Vec3::Zero()};
    e[0] += Law::normalEnergy(mat, g);
    e[1] += Law::tangentialEnergy(mat, xi);
  };
  const bool poly = w.shape == GrainShape::kSpheroPolyhedron;
  const ShapeTable& s = w.shapes;
  const std::vector<Vec3>& vw = w.vert_world;
  for (const GrainPair& p : store.pairs) {
    const double r_sum = w.radius[p.a] + w.radius[p.b];
    if (!poly) {
      const double dist = (w.x[p.b] - w.x[p.a]).norm();
      if (dist < r_sum) {
        spring(m, r_sum - dist, p.xi);
        // The rolling history is kept while a sphere contact touches (reset when it separates).
        e[2] += Law::rollingEnergy(m, w.radius[p.a] * w.radius[p.b] / r_sum, p.roll);
      }
      continue;
    }
    for (int f = p.begin; f < p.end; ++f) {
      const FeaturePair& fp = store.features[f];
      Vec3 ca, cb;
      if (!featureClosestPoints(s, vw.data(), w.normal_world.data(), store.feat_type[f], fp.fa, fp.fb, r_sum,
                                ca, cb))
        continue;
      const double dist = (cb - ca).norm();
      if (dist < r_sum) spring(m, r_sum - dist, fp.xi);
    }
  }
  for (int k = 0; k < 2; ++k) {
    if (!walls.present(k)) continue;
    const Wall& wall = walls.wall(k);
    const ContactMaterial& mw = wall.material;
    const WallHistory& h = walls.history(k);
    for (int i = 0; i < w.size(); ++i) {
      const double r = w.radius[i];
      if (!poly) {
        const double gap = wall.gap(w.x[i]);
        if (gap < r) {
          spring(mw, r - gap, h.xi[i]);
          e[2] += Law::rollingEnergy(mw, r, h.roll[i]);
        }
        continue;
      }
      for (int v = s.vert_begin[i]; v < s.vert_begin[i + 1]; ++v) {
        const double gap = wall.gap(vw[v]);
        if (gap < r) spring(mw, r - gap, h.xi[v]);
      }
    }
  }
  return e;
}

void EnergyAccount::resize(int n) {
  for (auto* a : {&parts.fd, &parts.td, &parts.ft, &parts.tt, &parts.tr}) a->assign(n, Vec3::Zero());
}

void EnergyAccount::clearParts() {
  for (auto* a : {&parts.fd, &parts.td, &parts.ft, &parts.tt, &parts.tr})
    for (Vec3& x : *a) x.setZero();
}

std::array<double, 3> EnergyAccount::dissipated(const std::array<double, 3>& el, double dt) const {
  // The work of a force evaluated at step k over the two half kicks it enters is dt F_k . v_k to
  // O(dt^3) (v_k, the full-step velocity, is the mean of the two half-step velocities), so the sum
  // over steps is the trapezoidal rule on the power; the end terms make it exactly that.
  const double h = 0.5 * dt;
  std::array<double, 3> wk{};
  for (int c = 0; c < 3; ++c) wk[c] = work[c] + h * (power_first[c] - power_last[c]);
  return {-wk[0], -wk[1] - (el[1] - elastic_t0), -wk[2] - (el[2] - elastic_r0)};
}

}  // namespace runout::engine

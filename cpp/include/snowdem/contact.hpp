// Grain-grain and grain-wall collision laws. A law is a pure function of the contact
// geometry, the relative velocity and the contact's history; the kernels that loop over
// contacts select the law once (template parameter), so there is no virtual call or branch
// on the law inside the loops.
//
//  * Hertz-Mindlin with Coulomb friction: the elastic reference law, used for verification
//    (Chung & Ooi 2011 benchmarks). Normal: F = 4/3 E* sqrt(R*) d^(3/2) with the
//    velocity-proportional dashpot 2 sqrt(5/6) beta sqrt(S_n m*) (Tsuji et al. 1992 form,
//    as in LIGGGHTS/LAMMPS); beta is mapped *exactly* from the wanted restitution by
//    integrating the dimensionless impact (hertz_beta_for_restitution). Tangential:
//    Mindlin no-slip stiffness S_t = 8 G* sqrt(R* d) on the tangential displacement history,
//    capped by Coulomb friction.
//  * Ice collision law of the reference paper (eqs. 8-9): loading stiffness k_l, unloading
//    stiffness k_unl and a plastic overlap (Walton & Braun 1986 hysteresis). k_l = pi R* H is
//    the perfectly plastic limit of a sphere pressed at the mean pressure H (Thornton 1997),
//    with H the ice hardness (eq. 4); k_unl = k_l / e(v_i)^2 makes the rebound reproduce the
//    ice restitution law (eq. 6) exactly at the impact speed v_i. Tangential force eq. 9:
//    a tangential damping coefficient capped by mu_ice (eq. 5), optionally with a spring.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "snowdem/ice.hpp"
#include "snowdem/vec.hpp"

namespace snowdem {

enum class ContactLawKind : int { Hertz = 0, Ice = 1 };

// History of one contact (pair or grain-wall), carried from step to step.
struct ContactHistory {
  Vec3 xi = Vec3::Zero();  // tangential spring: displacement (m, ice law) or force (N, Hertz)
  double dmax = 0.0;       // ice law: largest overlap reached (m), relative to offset
  double k_unl = 0.0;      // ice law: unloading stiffness fixed at first touch (N/m)
  double offset = 0.0;     // permanent overlap (m): a broken sintered neck touches at zero force
  double age = 0.0;        // physical time in contact (s)
  std::uint32_t flags = 0; // kTouching | kBonded
  std::uint32_t unused = 0; // padding, zeroed (see ContactLawParams)
  static constexpr std::uint32_t kTouching = 1u;
  static constexpr std::uint32_t kBonded = 2u;  // the pair became a bond: contact kernel skips it
  static constexpr std::uint32_t kFormBond = 4u;  // long enough in contact to sinter a bond
};

// Energy dissipated inside contacts during one step (J), summed over a kernel.
struct Dissipation {
  double friction = 0.0;
  double plastic = 0.0;
  double damping = 0.0;
  void add(const Dissipation& o) {
    friction += o.friction;
    plastic += o.plastic;
    damping += o.damping;
  }
};

// Everything a contact kernel needs, resolved from materials and temperature before a run.
// Padding is spelled out as zeroed members (here and in ContactHistory): checkpoints copy these
// records byte for byte, and unset padding made two saves of one state differ.
struct ContactLawParams {
  ContactLawKind kind = ContactLawKind::Hertz;
  std::int32_t unused_after_kind = 0;
  // Hertz-Mindlin
  double E_star = 0.0;  // effective modulus (Pa)
  double G_star = 0.0;  // effective shear modulus (Pa)
  double beta = 0.0;    // damping ratio from restitution (0 = elastic)
  // shared
  double mu = 0.0;      // Coulomb friction coefficient (Hertz), or cap of mu_ice (Ice)
  // Ice
  double hardness = 0.0;              // yield pressure of the contact (Pa), eq. 4
  double tangential_spring_ratio = 0; // k_t / k_l (0: eq. 9 as printed, purely viscous)
  double tangential_damping_ratio = 1;// c_t = 2 zeta sqrt(m* k_l)
  bool friction_from_ice_law = true;  // mu from eq. 5 (else the constant mu)
  char unused_after_switch[7] = {};
  double mu_prefactor = 0.0;          // eq. 5 collapsed: mu = mu_prefactor * v^(-mu_exponent)
  double mu_exponent = 0.5;
  double restitution_vc = 0.4;        // eq. 6
  double restitution_qe = 1.0;
  double restitution_floor = 0.05;    // e is not taken below this (keeps k_unl bounded)
  // time scaling: rate laws see physical velocities v / S
  double inv_time_scale = 1.0;
};

inline double ice_restitution_from(const ContactLawParams& p, double v) {
  double e = p.restitution_qe;
  if (v >= p.restitution_vc) {
    const double l = std::log10(v / p.restitution_vc);
    e *= std::pow(10.0, -l * l);
  }
  return std::max(e, p.restitution_floor);
}

inline double ice_friction(const ContactLawParams& p, double v_phys) {
  if (!p.friction_from_ice_law) return p.mu;
  const double v = std::max(v_phys, 1e-12);
  const double mu = (p.mu_exponent == 0.5) ? p.mu_prefactor / std::sqrt(v)
                                           : p.mu_prefactor * std::pow(v, -p.mu_exponent);
  return std::min(mu, p.mu);
}

// Geometry and kinematics of one contact, seen from grain i (normal n points from i to j;
// vrel is the velocity of j's contact point relative to i's).
struct ContactKinematics {
  double overlap;  // > 0 when touching (m)
  Vec3 n;
  Vec3 vrel;
  double R_eff;    // R* (m)
  double m_eff;    // m* (kg)
};

// Normal and tangential force on grain i. Updates history and dissipation. dt is the
// (simulation) time step. Returns false when not touching (history reset).
template <ContactLawKind Law>
inline bool contact_force(const ContactLawParams& p, const ContactKinematics& k, double dt,
                          ContactHistory& h, Vec3& F_on_i, Dissipation& dis);

template <>
inline bool contact_force<ContactLawKind::Hertz>(const ContactLawParams& p,
                                                 const ContactKinematics& k, double dt,
                                                 ContactHistory& h, Vec3& F_on_i,
                                                 Dissipation& dis) {
  const double d = k.overlap - h.offset;
  if (d <= 0.0) {
    h.xi.setZero();
    h.flags &= ~ContactHistory::kTouching;
    h.age = 0.0;
    F_on_i.setZero();
    return false;
  }
  h.flags |= ContactHistory::kTouching;
  h.age += dt / p.inv_time_scale;
  const double sqrtRd = std::sqrt(k.R_eff * d);
  const double Sn = 2.0 * p.E_star * sqrtRd;
  const double vn = k.vrel.dot(k.n);  // > 0 separating
  // elastic + damping (force magnitude, repulsive positive); no attraction
  const double Fel = (2.0 / 3.0) * Sn * d;
  const double cn = 1.8257418583505538 * p.beta * std::sqrt(Sn * k.m_eff);  // 2 sqrt(5/6)
  double Fn = Fel - cn * vn;
  if (Fn < 0.0) Fn = 0.0;
  dis.damping += (Fel - Fn) * vn * dt;  // work of the dashpot part actually applied
  // tangential: incremental Mindlin force (dF = S_t(d) ds, as in Kratos'
  // DEM_D_Hertz_viscous_Coulomb), so force built at small overlap keeps its small stiffness;
  // h.xi holds the elastic tangential force (N). In sliding the spring carries the Coulomb
  // force itself (no dashpot), so the stored energy stays bounded by (mu F_n)^2 / (2 S_t).
  const Vec3 vt = k.vrel - vn * k.n;
  rotate_into_plane(h.xi, k.n);
  const double St = 8.0 * p.G_star * sqrtRd;
  const double e_old = 0.5 * h.xi.squaredNorm() / St;
  h.xi += St * dt * vt;
  const double ct = 1.8257418583505538 * p.beta * std::sqrt(St * k.m_eff);
  Vec3 Ft = h.xi + ct * vt;
  const double Fmax = p.mu * Fn;
  const double Ft2 = Ft.squaredNorm();
  const bool sliding = Ft2 > Fmax * Fmax;
  if (sliding) {
    Ft *= Fmax / std::sqrt(Ft2);
    h.xi = Ft;
  }
  // energy the tangential force absorbed this step, net of the change of its stored part
  const double absorbed = Ft.dot(vt) * dt - (0.5 * h.xi.squaredNorm() / St - e_old);
  (sliding ? dis.friction : dis.damping) += absorbed;
  F_on_i = -Fn * k.n + Ft;
  return true;
}

template <>
inline bool contact_force<ContactLawKind::Ice>(const ContactLawParams& p,
                                               const ContactKinematics& k, double dt,
                                               ContactHistory& h, Vec3& F_on_i,
                                               Dissipation& dis) {
  const double d = k.overlap - h.offset;
  const double kl = kPi * k.R_eff * p.hardness;
  const double vn = k.vrel.dot(k.n);
  if (d <= 0.0) {
    h.xi.setZero();
    h.flags &= ~ContactHistory::kTouching;
    h.dmax = 0.0;
    h.k_unl = 0.0;
    h.age = 0.0;
    F_on_i.setZero();
    return false;
  }
  if (!(h.flags & ContactHistory::kTouching) || h.k_unl == 0.0) {
    // first touch: the impact speed fixes the unloading stiffness (eq. 6 -> eq. 8)
    const double vi = std::max(-vn, 0.0) * p.inv_time_scale;
    const double e = ice_restitution_from(p, vi);
    h.k_unl = kl / (e * e);
    h.flags |= ContactHistory::kTouching;
  }
  h.age += dt / p.inv_time_scale;
  double Fn;
  if (d >= h.dmax) {  // loading branch
    const double ratio = 1.0 - kl / h.k_unl;
    dis.plastic += 0.5 * kl * ratio * (d * d - h.dmax * h.dmax);
    h.dmax = d;
    Fn = kl * d;
  } else {  // unloading / reloading branch below the largest overlap
    const double dp = h.dmax * (1.0 - kl / h.k_unl);
    Fn = h.k_unl * (d - dp);
    if (Fn < 0.0) Fn = 0.0;
  }
  // tangential (eq. 9), velocities at physical rate: dashpot c_t v (+ spring k_t xi),
  // capped by mu_ice F_n; in sliding the spring carries the whole Coulomb force
  const Vec3 vt = k.vrel - vn * k.n;
  const double vt_phys = vt.norm() * p.inv_time_scale;
  const double mu = ice_friction(p, vt_phys);
  const double ct = 2.0 * p.tangential_damping_ratio * std::sqrt(k.m_eff * kl) * p.inv_time_scale;
  const double Fmax = mu * Fn;
  Vec3 Ft;
  double e_old = 0.0, e_new = 0.0;
  bool sliding;
  if (p.tangential_spring_ratio > 0.0) {
    const double kt = p.tangential_spring_ratio * kl;
    rotate_into_plane(h.xi, k.n);
    e_old = 0.5 * kt * h.xi.squaredNorm();
    h.xi += vt * dt;
    Ft = kt * h.xi + ct * vt;
    const double Ft2 = Ft.squaredNorm();
    sliding = Ft2 > Fmax * Fmax;
    if (sliding) {
      Ft *= Fmax / std::sqrt(Ft2);
      h.xi = Ft / kt;
    }
    e_new = 0.5 * kt * h.xi.squaredNorm();
  } else {
    Ft = ct * vt;
    const double Ft2 = Ft.squaredNorm();
    sliding = Ft2 > Fmax * Fmax;
    if (sliding) Ft *= Fmax / std::sqrt(Ft2);
  }
  const double absorbed = Ft.dot(vt) * dt - (e_new - e_old);
  (sliding ? dis.friction : dis.damping) += absorbed;
  F_on_i = -Fn * k.n + Ft;
  return true;
}

// Elastic energy stored in a contact (J), for the energy balance.
inline double contact_stored_energy(const ContactLawParams& p, const ContactKinematics& k,
                                    const ContactHistory& h) {
  const double d = k.overlap - h.offset;
  if (d <= 0.0) return 0.0;
  if (p.kind == ContactLawKind::Hertz) {
    const double sqrtRd = std::sqrt(k.R_eff * d);
    const double Sn = 2.0 * p.E_star * sqrtRd;
    const double St = 8.0 * p.G_star * sqrtRd;
    // integral of 4/3 E* sqrt(R*) d^(3/2): (2/5) F_el d = (4/15) S_n d^2; tangential F^2 / (2 S_t)
    return (4.0 / 15.0) * Sn * d * d + 0.5 * h.xi.squaredNorm() / St;
  }
  const double kl = kPi * k.R_eff * p.hardness;
  double Fn;
  if (d >= h.dmax) Fn = kl * d;
  else Fn = std::max(0.0, h.k_unl * (d - h.dmax * (1.0 - kl / h.k_unl)));
  double E = (h.k_unl > 0.0) ? 0.5 * Fn * Fn / h.k_unl : 0.5 * kl * d * d;
  if (p.tangential_spring_ratio > 0.0) E += 0.5 * p.tangential_spring_ratio * kl * h.xi.squaredNorm();
  return E;
}

// Damping ratio beta of the Hertz dashpot that gives restitution e (exact for the Hertz
// law with no attractive force, found by integrating the dimensionless impact
// x'' = -x^(3/2) - sqrt(5) beta x^(1/4) x'). Defined in contact.cpp.
double hertz_restitution_for_beta(double beta);
double hertz_beta_for_restitution(double e);

}  // namespace snowdem

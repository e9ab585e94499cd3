// Sintered ice bonds (reference paper, sect. 2.2, eqs. 10-16): the state of one bond and the
// laws that update it. The kernel that loops over bonds lives in bond_forces.cpp (vectorised:
// bond_simd_kernel.inc).
//
// Kinematics (eq. 11): normal strain from the current centre distance (exact, no drift);
// shear, torsion and bending strains accumulated from the relative translational and
// rotational velocities at the bond, rotated with the bond normal.
// Constitutive law (eq. 13, corrected, see docs/physics.md): sigma_n = E eps_n,
// tau_s = G gamma_s, tau_t = G gamma_t (peripheral torsion strain phi_t r_b / L_b),
// sigma_b = E gamma_b (peripheral bending strain phi_b r_b / L_b).
// Forces and moments (eqs. 14-15): F = sigma A, M_t = tau_t J / r_b, M_b = sigma_b I / r_b.
// Creep (eqs. 10, 12): the viscoplastic part of each component relaxes its stress by the ice
// creep law; updated exactly (power law) or implicitly (sinh law) so any step is stable.
// Growth (eq. 16): the neck radius grows with the compressive creep displacement.
// Fracture: maximum principal stress at the bond periphery against the tensile strength of
// ice, minimum principal stress against its compressive strength.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "snowdem/bond_simd.hpp"
#include "snowdem/contact.hpp"
#include "snowdem/ice.hpp"
#include "snowdem/vec.hpp"

namespace snowdem {

enum class BondFailure : std::int32_t { None = 0, Tension = 1, Shear = 2, Compression = 3 };
enum class CreepIntegrator : int { Exact = 0, Implicit = 1, Explicit = 2 };

// A bond's state is kept in two records, split by how often the step touches them (issue 8):
// Bond holds what the bond kernel reads and writes every step -- the pair, whether it is
// intact, the 13 doubles of its mechanical state, its strength and the lever of grain i --
// 136 bytes, stored field by field in tiles of 8 bonds (BondTiles, bond_tiles.hpp);
// BondHistory (same index) holds what only formation, fracture and broken pairs use. Before
// the split one 232-byte record streamed through the caches whole every step.
struct Bond {
  std::uint32_t i = 0, j = 0;
  std::int32_t intact = 1;
  std::int32_t unused = 0;   // padding: the state starts on an 8-byte boundary
  // mechanical state: 13 doubles (simd::BondTile keeps them field by field in this order)
  double radius = 0.0;       // neck radius r_b (m), evolves by eq. 16
  double length = 0.0;       // L_b (m): centre distance when the bond formed
  double cap_radius = 0.0;   // R_ij of eq. 16: the smaller grain radius (m)
  // elastic strains (dimensionless)
  double eps_n = 0.0;        // normal (tension > 0)
  Vec3 gam_s = Vec3::Zero(); // shear (engineering), in the plane normal to the bond
  double gam_t = 0.0;        // torsion, peripheral
  Vec3 gam_b = Vec3::Zero(); // bending, peripheral, axis vector in the bond plane
  // accumulated viscoplastic normal strain (signed; the neck grows with its compressive
  // increments, eq. 16). The shear, torsion and bending components' viscoplastic strains feed
  // nothing -- no law reads them, no output showed them -- and are not kept (session 12); the
  // energy their creep releases is in the ledger's creep term.
  double vp_n = 0.0;
  double inv_length = 0.0;   // 1 / length, set with it (set_length): the kernels multiply by it
  double strength_factor = 1.0; // strength relative to the ice strengths (new, weak necks)
  double lever_i = 0.5;      // r_i / (r_i + r_j): grain i's share of the centre distance
  // The bond's age is not kept: it is the time since BondHistory::formed_at (to broken_at once
  // broken), which output derives; summing the step each step only accumulated round-off.

  void set_length(double L) {
    length = L;
    inv_length = 1.0 / L;
  }
  void set_lever(double ri, double rj) { lever_i = ri / (ri + rj); }
};

// The rest of a bond's record: when it formed and broke, how, and the collision state of the
// pair once broken.
struct BondHistory {
  double formed_at = 0.0;    // physical time of formation (s); 0 for initial bonds
  double broken_at = -1.0;   // physical time of fracture (s), -1 while intact
  std::int32_t failure = 0;  // BondFailure
  std::int32_t unused = 0;
  ContactHistory contact;    // collision state of the pair once broken
};

// Material and switches of the bond laws, resolved for one run.
struct BondLawParams {
  double E = 0.0, G = 0.0;         // Pa, at the run temperature (eq. 1)
  double creep_uniaxial = 0.0;     // C_u (eq. 2/3), 1/(s Pa^n)
  double creep_shear = 0.0;        // C_s for engineering shear strain
  double creep_activation = 0.0;   // Q used for the pressure-melting correction (J/mol)
  double temperature = 263.15;     // K
  IceParams ice;                   // creep law form (power/sinh), n, alpha, melting slope
  CreepIntegrator integrator = CreepIntegrator::Exact;
  double tensile_strength = 1.1e6;      // Pa
  double compressive_strength = 10.0e6; // Pa
  bool creep = true;
  bool growth = true;
  bool fracture = true;
  bool pressure_melting = false;
  bool rotation = true;
  bool aging = false;              // neck growth with time (sintering law)
  bool heal = false;               // broken bonds whose surfaces stay in contact re-sinter
  double damping_ratio = 0.0;      // bond dashpots, fraction of critical per mode
  bool nominal_fracture = false;   // criterion on the neck's mean stresses (no bending, torsion)
  double formation_time = 1.0;     // s of contact before (re-)sintering
  double formation_radius_ratio = 0.0;
  double formation_strength_factor = 1.0;
  double inv_time_scale = 1.0;
  double max_radius_ratio = 1.0;   // r_b <= ratio * cap_radius
  double growth_factor = 1.0;      // fraction of the creep shortening that grows the neck (eq. 16)
};

// Section properties of a circular neck.
inline double bond_area(double r) { return kPi * r * r; }
inline double bond_inertia(double r) { return 0.25 * kPi * r * r * r * r; }  // I
inline double bond_polar(double r) { return 0.5 * kPi * r * r * r * r; }     // J
// (The bond kernels need them over r_b and r_b^2 -- the moments J / r_b = A r_b / 2, I / r_b =
// A r_b / 4, the peripheral strain energies J / r_b^2 = A / 2, I / r_b^2 = A / 4 -- and form them
// from the area, with the moduli and the 1/2 of the energies folded in: bond_forces.cpp.)

// Relax a stress over a physical time dt_phys at a constant elastic modulus M under the creep
// law rate = coef * f(sigma). Given the trial stress (elastic predictor) and the stress at the
// start of the step (for the explicit rule), returns the end stress.
//  Exact (power law): d sigma/dt = -M coef sigma^n  =>
//     sigma = s_tr [1 + (n-1) M coef |s_tr|^(n-1) dt]^(-1/(n-1))  (never overshoots zero)
//  Implicit: backward Euler, sigma + M coef dt f(sigma) = s_tr, solved by safeguarded Newton.
//  Explicit (paper eq. 12 as printed): sigma = s_tr - M coef dt f(sigma_old), for comparison.
double relax_stress_general(const IceParams& ice, CreepIntegrator integ, double M, double coef,
                            double dt_phys, double s_trial, double s_old);

// The hot path: the exact update of the power law with n = 3 (closed form, no iteration; the
// only law the vectorised kernel covers). It needs no stress of the previous step.
inline bool exact_cubic_creep(const IceParams& ice, CreepIntegrator integ) {
  return integ == CreepIntegrator::Exact && ice.creep_law == CreepLaw::Power && ice.creep_exponent == 3.0;
}

// The creep step x = 2 M coef dt |s_tr|^2 of the exact update with n = 3: its argument below, and
// what System::max_creep_step reports (the vectorised kernel forms it in the same order).
inline double cubic_creep_step(double M, double coef, double dt_phys, double s_trial) {
  return 2.0 * M * coef * dt_phys * s_trial * s_trial;
}

// The objective update of a bond's shear and bending strains (rotate_into_plane of vec.hpp on
// both): each loses its part along the new bond axis, d = n . v, and gets its length back by the
// factor sqrt(|v|^2 / (|v|^2 - d^2)) = (1 - y)^(-1/2), y = d^2 / |v|^2 (|n| = 1 to round-off).
// In a step a bond turns by far less than 1e-3 rad, so y is tiny and the series 1 + y/2 + 3y^2/8
// is exact to round-off (below y = 1e-6 the next term, 5/16 y^3, is under 3e-19); one division
// serves both vectors (1 / |s|^2 = |b|^2 q, 1 / |b|^2 = |s|^2 q, q = 1 / (|s|^2 |b|^2)). Where y
// is above the limit -- a bond turned fast, or the product of the squared lengths out of range
// (y is then inf or NaN) -- the vector takes rotate_into_plane's division and root. Between creep
// updates these two rotations were the step's only roots and divisions besides the bond
// length's (the profile's largest spot, about 16 % of the vectorised kernel's samples); the
// vectorised kernels repeat this lane by lane. A zero vector stays as it is.
inline void rotate_strains_into_plane(Vec3& s, Vec3& b, const Vec3& n) {
  const double ls2 = s.squaredNorm(), lb2 = b.squaredNorm();
  const double ds = n.dot(s), db = n.dot(b);
  const Vec3 us = s - n * ds, ub = b - n * db;
  const double ps = ls2 == 0.0 ? 1.0 : ls2, pb = lb2 == 0.0 ? 1.0 : lb2;
  const double q = 1.0 / (ps * pb);
  const double ys = ds * ds * (pb * q), yb = db * db * (ps * q);
  auto restored = [](const Vec3& u, double len2, double y) -> Vec3 {
    if (y < simd::kPlaneSeriesLimit) return u * (1.0 + y * (0.5 + 0.375 * y));
    const double new2 = u.squaredNorm();
    return new2 > 0.0 ? Vec3(u * std::sqrt(len2 / new2)) : u;
  };
  if (ls2 != 0.0) s = restored(us, ls2, ys);
  if (lb2 != 0.0) b = restored(ub, lb2, yb);
}

// sigma / s_tr of the exact update with n = 3, r = (1 + x)^(-1/2) with x = 2 M coef dt |s_tr|^2,
// and q = 1 - r, the fraction of the strain that creeps. Below x = 1e-4 (the usual step: creep is
// slow against the grain vibration) q is its series x/2 - 3/8 x^2 + 5/16 x^3 - 35/128 x^4 (the
// next term is below 5e-17 of q) and r = 1 - q, which saves a division and a square root per
// component; above it q = 1 - r (relative error below 1e-16 / x). The vectorised kernels repeat
// it lane by lane.
inline double relax_ratio_cubic(double x, double& q) {
  if (x < simd::kRelaxSeriesLimit) {
    q = x * (0.5 - x * (0.375 - x * (0.3125 - x * 0.2734375)));
    return 1.0 - q;
  }
  const double r = 1.0 / std::sqrt(1.0 + x);
  q = 1.0 - r;
  return r;
}
inline double relax_ratio_cubic(double x) {
  double q;
  return relax_ratio_cubic(x, q);
}

// The kernels' form of the exact cubic update, for a strain component e (a vector strain: its
// length) with s2 = e^2: x = k s2 with k = cubic_creep_coefficient(M, coef, dt) = 2 M^3 coef dt
// (cubic_creep_step with s_tr = M e, equal up to rounding), formed once per bond and step, so no
// component needs its stress -- nor a vector its length, whose square root was two of the creep
// update's four roots. Returns the ratio r = e / e_tr and sets q = 1 - r (relax_ratio_cubic) and
// `released` = s2 (1 - r^2) = s2 q (2 - q), the factor of the energy density 0.5 M s2 (1 - r^2)
// the step releases. Where q is the series, the creep increment e_tr q and released keep every
// digit: e_tr - r e_tr and s2 - (r e_tr)^2 of before kept only log10(1 / x) of them (6 of 16 at
// x = 1e-10, a usual step). x_max gathers x.
inline double cubic_creep_coefficient(double M, double coef, double dt_phys) {
  return 2.0 * M * M * M * dt_phys * coef;
}
inline double relax_cubic(double k, double s2, double& q, double& released, double& x_max) {
  const double x = k * s2;
  if (x > x_max) x_max = x;
  const double r = relax_ratio_cubic(x, q);
  released = s2 * (q * (2.0 - q));
  return r;
}

// Neck growth (eq. 16) in one creep update: the cap height h = sqrt(R^2 - r_b^2) shrinks by the
// creep shortening, h_new = h + d (d = f L d(eps_vp) < 0), and the radius becomes
// r_new = sqrt(R^2 - h_new^2), capped at r_cap. Written r_new = r_b sqrt(1 + z) with
// z = -d (h + h_new) / r_b^2 (as R^2 - h_new^2 = r_b^2 + h^2 - h_new^2), and below
// kGrowthSeriesLimit (the usual update) sqrt(1 + z) - 1 = g = z/2 - z^2/8 + z^3/16 (the next term,
// 5/128 z^4, is below 4e-18 of r_b, under the rounding of r_new): one root, for h, and one
// division, side by side, where the form before took two roots and a division one after the
// other (its largest stall in the kernel's profile). It is also closer: r_b + r_b g keeps the
// increment to the rounding of r_b itself, where h + d and R^2 - h_new^2 each rounded at the
// scale of h and R^2. (An update that grows r_b by less than half its last bit -- real-time
// creep, d ~ 1e-20 m -- is lost either way.)
// h_new <= 0 (the cap flattened through) gives R. Returns r_new; f gets r_new / r_b, the factor
// of the peripheral strains. The vectorised kernels repeat this lane by lane.
inline double grown_neck_radius(double rb, double R, double rcap, double d, double& f) {
  const double h = std::sqrt(std::max(R * R - rb * rb, 0.0));
  const double h_new = h + d;
  const double z = -d * (h + h_new) / (rb * rb);
  double r_new;
  if (h_new > 0.0 && z < simd::kGrowthSeriesLimit) {
    const double g = z * (0.5 - z * (0.125 - z * 0.0625));
    f = 1.0 + g;
    r_new = rb + rb * g;
  } else {
    r_new = h_new > 0.0 ? rb * std::sqrt(1.0 + z) : R;
    f = r_new / rb;
  }
  if (r_new > rcap) {
    r_new = rcap;
    f = rcap / rb;
  }
  return r_new;
}

// The ratio sigma / s_tr of relax_stress: the hot path (exact power law, n = 3) inline, every
// other law and integrator through relax_stress_general. The kernels relax a strain by this
// ratio, which spares them the divisions by the modulus. A zero trial stress stays zero (the
// explicit rule would move it by the old stress's creep; that demonstration-only case is lost).
inline double relax_ratio(const IceParams& ice, CreepIntegrator integ, double M, double coef, double dt_phys,
                          double s_trial, double s_old) {
  if (exact_cubic_creep(ice, integ)) return relax_ratio_cubic(cubic_creep_step(M, coef, dt_phys, s_trial));
  if (s_trial == 0.0) return 1.0;
  return relax_stress_general(ice, integ, M, coef, dt_phys, s_trial, s_old) / s_trial;
}

// The stress itself (unit tests and the Python binding check it against the closed forms).
inline double relax_stress(const IceParams& ice, CreepIntegrator integ, double M, double coef,
                           double dt_phys, double s_trial, double s_old) {
  if (exact_cubic_creep(ice, integ))
    return s_trial * relax_ratio_cubic(cubic_creep_step(M, coef, dt_phys, s_trial));
  return relax_stress_general(ice, integ, M, coef, dt_phys, s_trial, s_old);
}

}  // namespace snowdem

// Bond kernel: strains from the grains' relative motion, creep, neck growth, stresses,
// forces and moments, and fracture (see bond.hpp for the laws and their sources). A broken
// bond stays in the bond list as an ordinary collision contact of its pair (behind the intact
// ones after a compaction: bond_order.cpp).
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "snowdem/system.hpp"

#include "snowdem/bond_simd.hpp"
#include "snowdem/parallel.hpp"

namespace snowdem {

namespace {

// Creep coefficient at the bond, with the melting-point depression of a compressed neck:
// the ice creeps as if it were warmer by (dT_m/dp) p (homologous temperature), kept below
// the melting point.
inline double pressure_melting_factor(const BondLawParams& p, double sigma_n) {
  if (!p.pressure_melting || sigma_n >= 0.0) return 1.0;
  double Teff = p.temperature + p.ice.melting_slope * (-sigma_n);
  Teff = std::min(Teff, kIcePointK - 1e-3);
  const double x = p.creep_activation / kGasConstant * (1.0 / p.temperature - 1.0 / Teff);
  // a compressed neck at a few MPa warms by hundredths of a kelvin: a short series is exact
  // to 1e-9 there and avoids an exp per bond and step
  return x < 0.02 ? 1.0 + x * (1.0 + x * (0.5 + x * (1.0 / 6.0 + x * (1.0 / 24.0)))) : std::exp(x);
}

// One strain component's creep: returns the ratio e / e_tr by which its strain relaxes, and sets
// q = 1 - e / e_tr and `released` = e_tr^2 - e^2. The exact cubic update (cubic:
// exact_cubic_creep) by relax_cubic of bond.hpp with its coefficient k, gathering x into x_max;
// any other law or integrator by relax_ratio, which needs the trial and previous stresses M e_tr
// and M e_old.
inline double relax_strain(const BondLawParams& p, bool cubic, double M, double coef, double k, double dtp,
                           double e_tr, double e_old, double& q, double& released, double& x_max) {
  const double s2 = e_tr * e_tr;
  if (cubic) return relax_cubic(k, s2, q, released, x_max);
  const double r = relax_ratio(p.ice, p.integrator, M, coef, dtp, M * e_tr, M * e_old);
  const double e = e_tr * r;
  q = 1.0 - r;
  released = s2 - e * e;
  return r;
}

// The same for a vector strain (shear, bending): its length relaxes, its direction stays; returns
// the released e_tr^2 - e^2 of its length. The exact cubic update needs only the squared length;
// the length itself (a root) only the others.
inline double relax_vector(const BondLawParams& p, bool cubic, double M, double coef, double k, double dtp,
                           Vec3& strain, const Vec3& strain_old, double& x_max) {
  const double g2 = strain.squaredNorm();
  double released = 0.0, q;
  double r;
  if (cubic) {
    r = relax_cubic(k, g2, q, released, x_max);
  } else {
    if (g2 == 0.0) return 0.0;
    const double g_tr = std::sqrt(g2);
    r = relax_ratio(p.ice, p.integrator, M, coef, dtp, M * g_tr, M * strain_old.norm());
    const double g = g_tr * r;
    released = g2 - g * g;
  }
  strain *= r;
  return released;
}

// Principal stresses at the neck against the strengths of ice, without square roots: with
// s1,3 = smax,min / 2 +- sqrt(smax,min^2 / 4 + tau^2) and strengths c, d >= 0,
// s1 >= c  <=>  tau^2 >= c (c - smax)   and   -s3 >= d  <=>  tau^2 >= d (d + smin)
// (squaring is safe: where the right-hand side of the root inequality is negative, these hold
// too). Tension against shear by smax >= tau, i.e. smax >= 0 and smax^2 >= tau^2.
// tau2 is tau^2; the vectorised kernel repeats this lane by lane.
inline BondFailure failure_mode(const BondLawParams& p, const Bond& b, double smax, double smin, double tau2) {
  const double c = p.tensile_strength * b.strength_factor, d = p.compressive_strength * b.strength_factor;
  if (tau2 >= c * (c - smax)) return (smax >= 0.0 && smax * smax >= tau2) ? BondFailure::Tension : BondFailure::Shear;
  if (tau2 >= d * (d + smin)) return BondFailure::Compression;
  return BondFailure::None;
}

// A bond breaks: its elastic energy is dissipated, the fracture surface touches at zero force
// and the sintered overlap becomes permanent. Returns the dissipated energy (J).
inline double break_bond(const BondLawParams& p, Bond& b, BondHistory& h, BondFailure mode, double sn, const Vec3& ts, double tt,
                         double sbn, double rb, double L0, double overlap, double when) {
  const double E = p.E, G = p.G;
  const double A = bond_area(rb), I = bond_inertia(rb), J = bond_polar(rb);
  const double e = 0.5 * (sn * sn / E * A * L0 + ts.squaredNorm() / G * A * L0 + tt * tt / G * J * L0 / (rb * rb) +
                          sbn * sbn / E * I * L0 / (rb * rb));
  b.intact = 0;
  h.failure = static_cast<std::int32_t>(mode);
  h.broken_at = when;
  h.contact = ContactHistory();
  h.contact.offset = std::max(0.0, overlap);
  return e;
}

// The vectorised intact-bond kernel for this CPU (bond_simd.hpp); the environment variable
// SNOWDEM_BOND_KERNEL = scalar | sse2 | avx2 | avx512, read when a System is built, forces one
// (or the best the CPU has below it), so that tests can compare them; sse2-ahead (never chosen
// otherwise) is the SSE2 kernel with the AVX-512 kernel's order of work (kHeadAhead).
struct KernelChoice {
  System::BondKernelFn fn = nullptr;
  const char* name = "scalar";
};

KernelChoice choose_bond_kernel() {
  KernelChoice c;
#ifdef SNOWDEM_SIMD_BONDS
  static const bool avx512 = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
                             __builtin_cpu_supports("avx512vl");
  static const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  const char* want = std::getenv("SNOWDEM_BOND_KERNEL");
  const std::string w = want ? want : "auto";
  if (w == "scalar") return c;
  if (w == "sse2-ahead") return {simd::bond_kernel_sse2_ahead, "sse2-ahead"};
  if ((w == "auto" || w == "avx512") && avx512) return {simd::bond_kernel_avx512, "avx512"};
  if ((w == "auto" || w == "avx512" || w == "avx2") && avx2) return {simd::bond_kernel_avx2, "avx2"};
  return {simd::bond_kernel_sse2, "sse2"};
#else
  return c;
#endif
}

}  // namespace

void System::select_bond_kernel_() {
  const KernelChoice c = choose_bond_kernel();
  bond_kernel_fn_ = c.fn;
  bond_kernel_name_ = bond_kernel_fn_ ? c.name : "scalar";
}

// The vectorised kernel covers the usual law: exact power-law creep with n = 3, rotation on,
// no bond dashpots, no aging. Anything else runs the scalar kernel.
System::BondKernelFn System::active_bond_kernel_() const {
  const BondLawParams& p = bond_law_;
  const bool covered =
      p.creep && p.rotation && !p.aging && p.damping_ratio == 0.0 && exact_cubic_creep(p.ice, p.integrator);
  return covered ? bond_kernel_fn_ : nullptr;
}

double System::max_creep_step() const {
  return exact_cubic_creep(bond_law_.ice, bond_law_.integrator) ? creep_x_max_ : std::numeric_limits<double>::quiet_NaN();
}

double System::max_creep_split() const {
  return exact_cubic_creep(bond_law_.ice, bond_law_.integrator) ? creep_split_max_ : std::numeric_limits<double>::quiet_NaN();
}

namespace {

// The automatic creep interval (SystemConfig::creep_interval_auto) after an update that spanned
// t_update of physical time with largest creep step x_update: x per step scales with the time a
// step spans (dt_step now), and the next interval keeps (N - 1) x per step within
// kAutoCreepSplitTarget. It at most doubles from one update to the next, so a run starts at
// N = 1 and the interval follows the loads up gradually; it drops at once when they rise.
long next_creep_interval(double x_update, double t_update, double dt_step, long n_last, long n_max) {
  double n = static_cast<double>(std::min(n_max, 2 * n_last));
  const double x_step = t_update > 0.0 ? x_update * (dt_step / t_update) : 0.0;
  if (x_step > 0.0) n = std::min(n, 1.0 + kAutoCreepSplitTarget / x_step);
  return std::max(1L, static_cast<long>(n));
}

}  // namespace

const char* System::bond_kernel() const { return active_bond_kernel_() ? bond_kernel_name_ : "scalar"; }

template <ContactLawKind L>
void System::bond_forces_() {
  const std::size_t nb = bonds_.size();
  if (nb == 0) return;
  const double dt = dt_;
  const BondLawParams& p = bond_law_;
  const double dtp = dt * time_scale_;  // physical time of this step
  // Multi-rate creep (SystemConfig::creep_interval): the creep update runs in every N-th step,
  // over the physical time gathered since the last one. A force evaluation without a step
  // (dt = 0) gathers nothing and leaves the creep alone, and so does a step with creep switched
  // off (set_physics): only time with creep on is relaxed.
  // A fixed N updates in the steps that are multiples of N; the automatic interval counts the
  // steps gathered since its last update, and also closes it in a step that forms bonds: a bond
  // formed inside an interval would otherwise creep, at the next update, over the time gathered
  // before it existed (and its load, new to the rule, could exceed the split target at once).
  // The new bonds then start the rule afresh from N = 1.
  const bool auto_interval = cfg_.creep_interval_auto;
  const long N = cfg_.creep_interval;
  bool creep_now = true;
  double dtp_creep = dtp;
  long steps_in_update = 1;
  if (N > 1 || auto_interval) {
    creep_now = false;
    if (dt > 0.0 && p.creep) {
      creep_pending_ += dtp;
      ++creep_steps_pending_;
      if (auto_interval ? creep_steps_pending_ >= creep_interval_now_ || bonds_forming_ : (step_ + 1) % N == 0) {
        creep_now = true;
        dtp_creep = creep_pending_;
        steps_in_update = creep_steps_pending_;
        creep_pending_ = 0.0;
        creep_steps_pending_ = 0;
      }
    }
  }
  const double E = p.E, G = p.G;
  // the exact cubic update's coefficients 2 M^3 C dt (bond.hpp, relax_cubic), each bond's
  // pressure-melting factor times these
  const bool cubic = exact_cubic_creep(p.ice, p.integrator);
  const double k_uniaxial = cubic_creep_coefficient(E, p.creep_uniaxial, dtp_creep);
  const double k_shear = cubic_creep_coefficient(G, p.creep_shear, dtp_creep);

  // Where the vectorised kernel covers the law, it updates each chunk's intact bonds and sums
  // their creep work (in the kCreepLanes partial sums of bond_simd.hpp); the loop below then books
  // the bonds that broke in this step and runs the broken ones. Same sums, same order, same
  // chunks as the scalar loop.
  const BondKernelFn kernel = active_bond_kernel_();
  const bool vec = kernel != nullptr;
  simd::BondKernelArgs a;
  if (vec) {
    bond_mode_.resize(nb);
    a.tiles = bonds_.data();
    a.n_bonds = nb;
    a.pos = st_.pos[0].data(); a.vel = st_.vel[0].data(); a.angvel = st_.angvel[0].data();
    a.n_grains = st_.n;
    a.F = bond_F_[0].data(); a.Ti = bond_Ti_[0].data(); a.Tj = bond_Tj_[0].data();
    a.mode = bond_mode_.data();
    a.dt = dt; a.E = E; a.G = G;
    a.creep_step = creep_now;
    a.k_uniaxial = k_uniaxial; a.k_shear = k_shear;
    a.growth = p.growth; a.fracture = p.fracture; a.nominal_fracture = p.nominal_fracture;
    a.pressure_melting = p.pressure_melting;
    a.temperature = p.temperature; a.melting_slope = p.ice.melting_slope;
    a.q_over_r = p.creep_activation / kGasConstant;
    a.tensile_strength = p.tensile_strength; a.compressive_strength = p.compressive_strength;
    a.max_radius_ratio = p.max_radius_ratio;
    a.growth_factor = p.growth_factor;
  }
  // The bonds in chunks of kBondChunk, balanced between the threads as they go (chunks.hpp): each
  // chunk's sums in its own slot, combined in chunk order below, so that they are the same for any
  // thread count; every bond writes only its own slots.
  bond_chunks_.reset(nb, kBondChunk, nthreads_);
  bond_chunk_acc_.assign(bond_chunks_.chunks(), BondAcc());
  parallel_region(nthreads_, [&] {
    const int t = thread_id();
    std::size_t c, k_begin, k_end;
    while (bond_chunks_.next(t, c, k_begin, k_end)) {
      BondAcc& acc = bond_chunk_acc_[c];
      // The chunk in three segments, any of them empty: before the broken tail (bond_order.cpp),
      // in it, and after it (bonds formed since the last compaction). The kernel runs the first
      // and the last; the tail is the loop's alone. Each segment's creep work is summed in its own
      // kCreepLanes partial sums and the segments are added in order, by the kernel and by the
      // scalar loop alike, so that both give the same sums.
      const std::size_t t0 = std::clamp(broken_tail_begin_, k_begin, k_end);
      const std::size_t t1 = std::clamp(broken_tail_end_, t0, k_end);
      double segment_creep[3] = {};
      double creep_sums[3][simd::kCreepLanes] = {};  // the scalar loop's partial sums, as the kernels' ones
      if (vec) {
        auto run_kernel = [&](std::size_t begin, std::size_t end, double& creep) {
          if (end <= begin) return;
          const simd::BondKernelSums sums = kernel(a, begin, end);
          creep = sums.creep;
          acc.x_max = std::max(acc.x_max, sums.x_max);
        };
        run_kernel(k_begin, t0, segment_creep[0]);
        if (t1 > t0) std::memset(&bond_mode_[t0], simd::kBrokenBond, t1 - t0);  // the loop's, intact or not
        run_kernel(t1, k_end, segment_creep[2]);
      }
      for (std::size_t k = k_begin; k < k_end; ++k) {
        if (vec) {
          // bonds the kernel updated that did not break need nothing more: skip 8 at a time
          std::uint64_t m8;
          while (k + 8 <= k_end && (std::memcpy(&m8, &bond_mode_[k], 8), m8 == 0)) k += 8;
          if (k >= k_end) break;
          const std::uint8_t m = bond_mode_[k];
          if (m == 0) continue;
          if (m != simd::kBrokenBond) {  // broke this step
            Bond b = bonds_.get(k);
            const double rb = b.radius;
            const double sn = E * b.eps_n, tt = G * b.gam_t;
            const Vec3 ts = G * b.gam_s, sb = E * b.gam_b;
            const double dist = (st_.pos[b.j] - st_.pos[b.i]).norm();
            acc.fracture += break_bond(p, b, bond_history_[k], static_cast<BondFailure>(bond_mode_[k]), sn, ts, tt, sb.norm(), rb,
                                       b.length, st_.radius[b.i] + st_.radius[b.j] - dist, physical_time_ + dtp);
            bonds_.set(k, b);
            bond_F_[k].setZero(); bond_Ti_[k].setZero(); bond_Tj_[k].setZero();
            continue;
          }
        }
        // a broken bond whose grains are apart and were not touching (most broken bonds, in most
        // steps) needs its grains, their distance and its contact history only: the same test as
        // the collision contact's below, without a copy of the whole record or the division for the
        // direction (x1.04-1.06 of a step with 28 % of the bonds broken, session 20)
        if (!bonds_.intact(k)) {
          const std::uint32_t i = bonds_.first(k), j = bonds_.second(k);
          const ContactHistory& c = bond_history_[k].contact;
          const double overlap = st_.radius[i] + st_.radius[j] - (st_.pos[j] - st_.pos[i]).norm();
          if (overlap - c.offset <= 0.0 && !(c.flags & ContactHistory::kTouching)) {
            bond_F_[k].setZero(); bond_Ti_[k].setZero(); bond_Tj_[k].setZero();
            continue;
          }
        }
        // the scalar kernel works on a copy of the bond's record, written back where it changed
        Bond b = bonds_.get(k);
        const std::uint32_t i = b.i, j = b.j;
        const Vec3 dx = st_.pos[j] - st_.pos[i];
        const double dist = dx.norm();
        const Vec3 n = dx * (1.0 / dist);
        const double ri = st_.radius[i], rj = st_.radius[j];
        if (!b.intact) {
          // collision contact of a broken pair (one that is apart and not touching left above)
          BondHistory& hist = bond_history_[k];
          ContactKinematics kin;
          kin.overlap = ri + rj - dist;
          kin.n = n;
          const double li = ri - 0.5 * kin.overlap, lj = rj - 0.5 * kin.overlap;
          kin.vrel = (st_.vel[j] - st_.angvel[j].cross(lj * n)) - (st_.vel[i] + st_.angvel[i].cross(li * n));
          kin.R_eff = ri * rj / (ri + rj);
          kin.m_eff = st_.mass[i] * st_.mass[j] / (st_.mass[i] + st_.mass[j]);
          Vec3 F;
          if (contact_force<L>(pair_law_, kin, dt, hist.contact, F, acc.contact)) {
            const Vec3 nxF = n.cross(F);
            bond_F_[k] = F; bond_Ti_[k] = li * nxF; bond_Tj_[k] = lj * nxF;
            if (p.heal && dt > 0.0 && hist.contact.age >= p.formation_time) {
              // the fracture surfaces stayed in contact long enough to sinter again: a new
              // neck, carrying the contact force so that nothing jumps
              const double cap = b.cap_radius;
              const double d_eff = std::max(0.0, kin.overlap - hist.contact.offset);
              double rb = std::max(std::sqrt(kin.R_eff * d_eff), cap * neck_ratio(p.ice, hist.contact.age, p.temperature));
              rb = std::min(std::max(rb, cap * p.formation_radius_ratio), p.max_radius_ratio * cap);
              const double A = bond_area(rb);
              b.radius = rb;
              b.set_length(dist);
              b.eps_n = F.dot(n) / (A * E);
              b.vp_n = -b.eps_n;
              b.gam_s = (F - F.dot(n) * n) / (A * G);
              b.gam_t = 0.0;
              b.gam_b.setZero();
              b.intact = 1;
              b.strength_factor = p.formation_strength_factor;
              hist.formed_at = physical_time_ + dtp;
              hist.failure = 0;
              hist.contact = ContactHistory();
              bonds_.set(k, b);
              ++acc.healed;
            }
          } else {
            bond_F_[k].setZero(); bond_Ti_[k].setZero(); bond_Tj_[k].setZero();
          }
          continue;
        }
        const double L0 = b.length;
        const double inv_L0 = b.inv_length;
        const double li = dist * b.lever_i, lj = dist - li;
        // (v_j - w_j x l_j n) - (v_i + w_i x l_i n), with fewer multiplies (the vector kernels'
        // order of operations, so that they stay bit-identical to this one)
        const Vec3 vrel = (st_.vel[j] - st_.vel[i]) - (lj * st_.angvel[j] + li * st_.angvel[i]).cross(n);
        const Vec3 vt = vrel - vrel.dot(n) * n;
        // objective update: carry tangential strains into the current bond plane (the bending
        // strain only with rotation: without it, it is not part of the model and is left alone)
        Vec3 gb_old = Vec3::Zero();
        rotate_strains_into_plane(b.gam_s, p.rotation ? b.gam_b : gb_old, n);
        const Vec3 gs_old = b.gam_s;
        const double dt_L = dt * inv_L0;
        b.gam_s += vt * dt_L;
        double rb = b.radius;
        const double gt_old = b.gam_t;
        if (p.rotation) {
          gb_old = b.gam_b;
          const Vec3 wrel = st_.angvel[j] - st_.angvel[i];
          const double wn = wrel.dot(n);
          const double peripheral = dt_L * rb;  // rotation -> peripheral strain
          b.gam_t += wn * peripheral;
          b.gam_b += (wrel - wn * n) * peripheral;
        }
        const double eps_old = b.eps_n;
        const double e_total = (dist - L0) * inv_L0;
        b.eps_n = e_total - b.vp_n;

        // creep (eq. 12), then neck growth by pressure sintering (eq. 16). Each component relaxes
        // its strain by the ratio sigma / s_tr; the released energy 0.5 (s_tr^2 - s^2) / M is
        // written 0.5 M (e_tr^2 - e^2) (relax_strain), so no division by a modulus is left.
        if (p.creep && creep_now) {
          const double A = bond_area(rb);
          const double fpm = pressure_melting_factor(p, E * b.eps_n);
          const double Cu = p.creep_uniaxial * fpm, Cs = p.creep_shear * fpm;
          const double ku = k_uniaxial * fpm, ks = k_shear * fpm;
          const double e_tr = b.eps_n;
          double q, released;
          relax_strain(p, cubic, E, Cu, ku, dtp_creep, e_tr, eps_old, q, released, acc.x_max);
          const double dvp = e_tr * q;  // the creep increment, to every digit (relax_cubic)
          b.vp_n += dvp;
          b.eps_n = e_total - b.vp_n;  // as the next step forms it: no jump where creep pauses
          // the work 0.5 M released x section x L0 of each mode, the sections A, A, J / r^2 =
          // A / 2 and I / r^2 = A / 4 and the length factored out
          double w_AL = (0.5 * E) * released;
          w_AL += (0.5 * G) * relax_vector(p, cubic, G, Cs, ks, dtp_creep, b.gam_s, gs_old, acc.x_max);
          if (p.rotation) {
            b.gam_t *= relax_strain(p, cubic, G, Cs, ks, dtp_creep, b.gam_t, gt_old, q, released, acc.x_max);
            w_AL += (0.25 * G) * released;
            w_AL += (0.125 * E) * relax_vector(p, cubic, E, Cu, ku, dtp_creep, b.gam_b, gb_old, acc.x_max);
          }
          const double w = w_AL * (A * L0);
          creep_sums[(k >= t0) + (k >= t1)][k % simd::kCreepLanes] += w;
          if (p.growth && dvp < 0.0) {
            const double R = b.cap_radius;
            const double rcap = p.max_radius_ratio * R;
            if (rb < rcap) {
              double f;
              const double rnew = grown_neck_radius(rb, R, rcap, dvp * L0 * p.growth_factor, f);  // dvp < 0: shortening
              // peripheral rotational strains are phi r_b / L: keep the rotations, rescale
              b.gam_t *= f;
              b.gam_b *= f;
              b.radius = rb = rnew;
            }
          }
        }

        // neck growth at rest by sintering (time law), when switched on
        if (p.aging) {
          const double R = b.cap_radius;
          const double rcap = p.max_radius_ratio * R;
          if (rb < rcap) {
            const double t_eq = sintering_age(p.ice, rb / R, p.temperature);
            const double rnew = std::min(R * neck_ratio(p.ice, t_eq + dtp, p.temperature), rcap);
            b.gam_t *= rnew / rb;
            b.gam_b *= rnew / rb;
            b.radius = rb = rnew;
          }
        }

        // stresses (eq. 13, corrected) and forces (eqs. 14-15)
        const double A = bond_area(rb);
        const double sn = E * b.eps_n;
        const Vec3 ts = G * b.gam_s;
        const double tt = G * b.gam_t;
        const Vec3 sb = E * b.gam_b;
        Vec3 F = (sn * n + ts) * A;  // on grain i
        // the moments tt J / r n + sb I / r, J / r = A r / 2 and I / r = A r / 4, the moduli
        // folded into the section factors (as the vector kernels do)
        Vec3 M = Vec3::Zero();
        if (p.rotation) M = (b.gam_t * ((0.5 * G) * (A * rb))) * n + b.gam_b * ((0.25 * E) * (A * rb));
        // bond dashpots (internal friction of the ice neck): c = 2 zeta sqrt(m* k) per mode,
        // on the relative velocities; the work they absorb is booked as damping
        if (p.damping_ratio > 0.0 && dt > 0.0) {
          const double mstar = st_.mass[i] * st_.mass[j] / (st_.mass[i] + st_.mass[j]);
          const double kn = E * A / L0, ks = G * A / L0;
          const double cz = 2.0 * p.damping_ratio;
          const Vec3 Fd = cz * std::sqrt(mstar * kn) * (vrel.dot(n) * n) + cz * std::sqrt(mstar * ks) * vt;
          F += Fd;
          acc.damping += Fd.dot(vrel) * dt;
          if (p.rotation) {
            const double Istar = st_.inertia[i] * st_.inertia[j] / (st_.inertia[i] + st_.inertia[j]);
            const Vec3 wrel = st_.angvel[j] - st_.angvel[i];
            const double wn = wrel.dot(n);
            const Vec3 Md = cz * std::sqrt(Istar * G * bond_polar(rb) / L0) * (wn * n) +
                            cz * std::sqrt(Istar * E * bond_inertia(rb) / L0) * (wrel - wn * n);
            M += Md;
            acc.damping += Md.dot(wrel) * dt;
          }
        }
        const Vec3 nxF = n.cross(F);
        Vec3 Ti = li * nxF + M, Tj = lj * nxF - M;

        // fracture: principal stresses at the most loaded point of the neck periphery
        // (peripheral: bending adds to the normal stress, torsion to the shear; nominal: the mean
        // stresses over the neck, and no square root at all)
        if (p.fracture) {
          double smax = sn, smin = sn, tau2 = ts.squaredNorm();
          if (!p.nominal_fracture) {
            const double sbn = sb.norm(), tau = std::sqrt(tau2) + std::fabs(tt);
            smax = sn + sbn;
            smin = sn - sbn;
            tau2 = tau * tau;
          }
          const BondFailure mode = failure_mode(p, b, smax, smin, tau2);
          if (mode != BondFailure::None) {
            acc.fracture += break_bond(p, b, bond_history_[k], mode, sn, ts, tt, sb.norm(), rb, L0, ri + rj - dist, physical_time_ + dtp);
            F.setZero(); Ti.setZero(); Tj.setZero();
          }
        }
        bonds_.set(k, b);
        bond_F_[k] = F;
        bond_Ti_[k] = Ti;
        bond_Tj_[k] = Tj;
      }
      for (int g = 0; g < 3; ++g) {
        if (!vec || g == 1)
          for (int s = 0; s < simd::kCreepLanes; ++s) segment_creep[g] += creep_sums[g][s];
        acc.creep += segment_creep[g];
      }
    }
  });
  long healed = 0;
  double x_update = 0.0;  // the largest creep step of this update (a maximum)
  for (const BondAcc& a : bond_chunk_acc_) {
    x_update = std::max(x_update, a.x_max);
    healed += a.healed;
    ledger_.creep += a.creep;
    ledger_.contact_damping += a.damping;
    ledger_.fracture += a.fracture;
    ledger_.friction += a.contact.friction;
    ledger_.plastic += a.contact.plastic;
    ledger_.contact_damping += a.contact.damping;
  }
  if (p.creep && creep_now && dt > 0.0) {
    creep_x_max_ = std::max(creep_x_max_, x_update);
    creep_split_max_ = std::max(creep_split_max_, x_update * static_cast<double>(steps_in_update - 1) /
                                                      static_cast<double>(steps_in_update));
    if (auto_interval)
      creep_interval_now_ = bonds_forming_ ? 1 : next_creep_interval(x_update, dtp_creep, dtp, creep_interval_now_, N);
  }
  if (healed > 0) {
    bonds_healed_ += healed;
    refresh_stability_();
  }
}

template void System::bond_forces_<ContactLawKind::Hertz>();
template void System::bond_forces_<ContactLawKind::Ice>();

void System::bond_stresses(std::size_t k, double& sigma_n, double& tau_s, double& tau_t,
                           double& sigma_b) const {
  if (k >= bonds_.size())
    throw std::out_of_range("bond index " + std::to_string(k) + " is not below the bond count " +
                            std::to_string(bonds_.size()));
  const Bond b = bonds_.get(k);
  sigma_n = bond_law_.E * b.eps_n;
  tau_s = bond_law_.G * b.gam_s.norm();
  tau_t = bond_law_.G * b.gam_t;
  sigma_b = bond_law_.E * b.gam_b.norm();
}

double System::stored_bonds() const {
  double e = 0.0;
  const double E = bond_law_.E, G = bond_law_.G;
  for (std::size_t k = 0; k < bonds_.size(); ++k) {
    if (!bonds_.intact(k)) continue;
    const Bond b = bonds_.get(k);
    const double rb = b.radius, L = b.length;
    const double A = bond_area(rb), I = bond_inertia(rb), J = bond_polar(rb);
    e += 0.5 * (E * b.eps_n * b.eps_n * A * L + G * b.gam_s.squaredNorm() * A * L +
                G * b.gam_t * b.gam_t * J * L / (rb * rb) + E * b.gam_b.squaredNorm() * I * L / (rb * rb));
  }
  return e;
}

}  // namespace snowdem

// System: construction and validation, time step and its stability limit, time stepping,
// health checks and energy bookkeeping. The force kernels are in forces.cpp and
// bond_forces.cpp.
#include "snowdem/system.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>

#include "snowdem/orientation.hpp"
#include "snowdem/parallel.hpp"

namespace snowdem {

namespace {
std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}
void require(bool ok, const std::string& name, double value, const std::string& allowed) {
  if (!ok)
    throw std::invalid_argument(name + " = " + num(value) + " is not allowed: " + allowed);
}

// The constants of the ice laws: finite, and positive where a law divides by them or takes
// their logarithm; then the moduli at the run temperature.
void check_material(const WallMaterial& mat) {
  require(std::isfinite(mat.friction) && mat.friction >= 0.0, "material.friction", mat.friction, "it must be >= 0");
  require(std::isfinite(mat.restitution) && mat.restitution > 0.0 && mat.restitution <= 1.0,
          "material.restitution", mat.restitution, "it must lie in (0, 1]");
  // a deformable wall takes the grains' range: a denormal modulus (1e-320, found by fuzzing) gave
  // the Hertz wall contact NaN stored and damping energies
  const bool rigid = mat.youngs_modulus == 0.0 || mat.youngs_modulus == std::numeric_limits<double>::infinity();
  require(rigid || (mat.youngs_modulus >= 1.0 && mat.youngs_modulus <= 1e15), "material.youngs_modulus",
          mat.youngs_modulus, "it must be 0 or inf (rigid) or lie in [1, 1e15] Pa");
  if (!rigid)
    require(std::isfinite(mat.poisson_ratio) && mat.poisson_ratio > -1.0 && mat.poisson_ratio < 0.5,
            "material.poisson_ratio", mat.poisson_ratio, "it must lie in (-1, 0.5)");
}

void validate_ice(const IceParams& p, double T) {
  auto pos = [](double v, const char* name, const char* unit) {
    require(std::isfinite(v) && v > 0.0, std::string("ice.") + name, v, std::string("it must be a finite number > 0") + unit);
  };
  auto nonneg = [](double v, const char* name, const char* unit) {
    require(std::isfinite(v) && v >= 0.0, std::string("ice.") + name, v, std::string("it must be a finite number >= 0") + unit);
  };
  auto finite = [](double v, const char* name) {
    require(std::isfinite(v), std::string("ice.") + name, v, "it must be finite");
  };
  pos(p.youngs_modulus_ref, "youngs_modulus_ref", " Pa");
  pos(p.shear_modulus_ref, "shear_modulus_ref", " Pa");
  pos(p.reference_temperature, "reference_temperature", " K");
  finite(p.modulus_temperature_coefficient, "modulus_temperature_coefficient");
  require(std::isfinite(p.creep_exponent) && p.creep_exponent >= 1.0 && p.creep_exponent <= 10.0,
          "ice.creep_exponent", p.creep_exponent, "it must lie in [1, 10]");
  nonneg(p.creep_prefactor_cold, "creep_prefactor_cold", " Pa^-n/s");
  nonneg(p.creep_activation_cold, "creep_activation_cold", " J/mol");
  nonneg(p.creep_prefactor_warm, "creep_prefactor_warm", " Pa^-n/s");
  nonneg(p.creep_activation_warm, "creep_activation_warm", " J/mol");
  pos(p.creep_switch_temperature, "creep_switch_temperature", " K");
  pos(p.sinh_alpha, "sinh_alpha", " 1/Pa");
  require(std::isfinite(p.neck_creep_enhancement) && p.neck_creep_enhancement >= 0.0 && p.neck_creep_enhancement <= 1e9,
          "ice.neck_creep_enhancement", p.neck_creep_enhancement, "it must lie in [0, 1e9]");
  pos(p.hardness_m, "hardness_m", "");
  nonneg(p.hardness_activation, "hardness_activation", " J/mol");
  pos(p.hardness_reference, "hardness_reference", " Pa");
  pos(p.hardness_reference_time, "hardness_reference_time", " s");
  pos(p.hardness_reference_temperature, "hardness_reference_temperature", " K");
  nonneg(p.friction_C, "friction_C", "");
  finite(p.friction_a, "friction_a");
  finite(p.friction_b, "friction_b");
  finite(p.friction_c, "friction_c");
  finite(p.friction_d, "friction_d");
  nonneg(p.friction_max, "friction_max", "");
  pos(p.thermal_conductivity, "thermal_conductivity", " W/(m K)");
  pos(p.heat_capacity, "heat_capacity", " J/(kg K)");
  pos(p.density, "density", " kg/m^3");
  pos(p.restitution_critical_velocity, "restitution_critical_velocity", " m/s");
  require(std::isfinite(p.restitution_quasi_elastic) && p.restitution_quasi_elastic > 0.0 &&
              p.restitution_quasi_elastic <= 1.0,
          "ice.restitution_quasi_elastic", p.restitution_quasi_elastic, "it must lie in (0, 1]");
  pos(p.sintering_exponent, "sintering_exponent", "");
  nonneg(p.sintering_activation, "sintering_activation", " J/mol");
  pos(p.sintering_reference_time, "sintering_reference_time", " s");
  pos(p.sintering_reference_temperature, "sintering_reference_temperature", " K");
  nonneg(p.melting_slope, "melting_slope", " K/Pa");
  const double E = youngs_modulus(p, T), G = shear_modulus(p, T), nu = E / (2.0 * G) - 1.0;
  if (!(std::isfinite(E) && E > 0.0 && std::isfinite(G) && G > 0.0 && nu > -1.0 && nu < 0.5))
    throw std::invalid_argument("the ice constants give E = " + num(E) + " Pa, G = " + num(G) + " Pa, nu = " + num(nu) +
                                " at " + num(T) + " K: ice.youngs_modulus_ref, ice.shear_modulus_ref and "
                                "ice.modulus_temperature_coefficient must give E, G > 0 and nu in (-1, 0.5)");
  const double H = hardness(p, 1.0, T);
  if (!(std::isfinite(H) && H > 0.0))
    throw std::invalid_argument("the ice constants give a hardness of " + num(H) + " Pa at " + num(T) +
                                " K: check ice.hardness_reference, ice.hardness_m, ice.hardness_activation");
  const double C = uniaxial_creep_coefficient(p, T);
  if (!std::isfinite(C))
    throw std::invalid_argument("the ice constants give a creep coefficient of " + num(C) +
                                " at " + num(T) + " K: check ice.creep_prefactor_* and ice.creep_activation_*");
}
}  // namespace

// ---------------------------------------------------------------------------------------
// construction

System::System(const Sample& sample, const SystemConfig& config) : cfg_(config) {
  sample.validate();
  const SystemConfig& c = cfg_;
  if (c.contact_law != "ice" && c.contact_law != "hertz")
    throw std::invalid_argument("contact_law = '" + c.contact_law +
                                "' is not known: choose 'ice' or 'hertz'");
  if (c.creep_integrator != "exact" && c.creep_integrator != "implicit" &&
      c.creep_integrator != "explicit")
    throw std::invalid_argument("creep_integrator = '" + c.creep_integrator +
                                "' is not known: choose 'exact', 'implicit' or 'explicit'");
  require(c.creep_interval >= 1 && c.creep_interval <= kMaxCreepInterval, "creep_interval", double(c.creep_interval),
          "it must lie in [1, " + std::to_string(kMaxCreepInterval) + "] steps (1 = creep every step)");
  // the automatic interval is steered by the creep step x, which only the exact n = 3 update forms
  if (c.creep_interval_auto && (c.creep_integrator != "exact" || c.ice.creep_law != CreepLaw::Power ||
                                c.ice.creep_exponent != 3.0))
    throw std::invalid_argument("creep_interval = 'auto' needs creep_integrator = 'exact' and the power creep law "
                                "with n = 3 (got '" + c.creep_integrator + "', " +
                                (c.ice.creep_law == CreepLaw::Power ? "power law" : "sinh law") + ", n = " +
                                std::to_string(c.ice.creep_exponent) +
                                "): it chooses the interval from the creep step of that update");
  if (c.creep_interval > 1 && (c.creep_integrator != "exact" || c.ice.creep_law != CreepLaw::Power))
    throw std::invalid_argument("creep_interval = " + std::to_string(c.creep_interval) +
                                " needs creep_integrator = 'exact' and the power creep law (got '" + c.creep_integrator +
                                "'" + (c.ice.creep_law == CreepLaw::Power ? "" : " with the sinh law") +
                                "): only the exact update spans several steps as it spans one");
  if (c.fracture_criterion != "peripheral" && c.fracture_criterion != "nominal")
    throw std::invalid_argument("fracture_criterion = '" + c.fracture_criterion +
                                "' is not known: choose 'peripheral' or 'nominal'");
  require(std::isfinite(c.temperature), "temperature", c.temperature, "it must be finite (K)");
  validate_ice(c.ice, c.temperature);
  require_below_melting(c.ice, c.temperature, 0.0, "temperature");
  require(std::isfinite(c.dt) && c.dt >= 0.0, "dt", c.dt, "the time step must be > 0 s (or 0 for automatic)");
  require(std::isfinite(c.timestep_fraction) && c.timestep_fraction > 0.0 && c.timestep_fraction <= 1.0,
          "timestep_fraction", c.timestep_fraction, "it must lie in (0, 1]");
  require(all_finite(c.gravity) && c.gravity.norm() <= 1e6, "gravity", c.gravity.norm(),
          "its magnitude must be finite and at most 1e6 m/s^2");
  require(std::isfinite(c.time_scale) && c.time_scale >= 1.0 && c.time_scale <= kMaxTimeScale, "time_scale",
          c.time_scale, "it must lie in [1, 1e12] (1 = real time)");
  require(std::isfinite(c.local_damping) && c.local_damping >= 0.0 && c.local_damping < 1.0,
          "local_damping", c.local_damping, "it must lie in [0, 1)");
  require(std::isfinite(c.density) && c.density >= 1e-3 && c.density <= 1e6, "density", c.density,
          "it must lie in [1e-3, 1e6] kg/m^3");
  require(std::isfinite(c.friction) && c.friction >= 0.0 && c.friction <= 100.0, "friction", c.friction,
          "it must lie in [0, 100]");
  require(std::isfinite(c.restitution) && c.restitution > 0.0 && c.restitution <= 1.0,
          "restitution", c.restitution, "it must lie in (0, 1]");
  require(std::isfinite(c.indentation_time) && c.indentation_time >= 1e-9 && c.indentation_time <= 1e9,
          "indentation_time", c.indentation_time, "it must lie in [1e-9, 1e9] s");
  require(std::isfinite(c.tangential_spring_ratio) && (c.tangential_spring_ratio >= 0.0 || c.tangential_spring_ratio == -1.0),
          "tangential_spring_ratio", c.tangential_spring_ratio, "it must be >= 0 (0 = eq. 9 as printed) or -1 (Mindlin ratio)");
  require(std::isfinite(c.tangential_damping_ratio) && c.tangential_damping_ratio >= 0.0,
          "tangential_damping_ratio", c.tangential_damping_ratio, "it must be >= 0");
  require(std::isfinite(c.tensile_strength) && c.tensile_strength >= 1e-3 && c.tensile_strength <= 1e12,
          "tensile_strength", c.tensile_strength, "it must lie in [1e-3, 1e12] Pa");
  require(std::isfinite(c.compressive_strength) && c.compressive_strength >= 1e-3 && c.compressive_strength <= 1e12,
          "compressive_strength", c.compressive_strength, "it must lie in [1e-3, 1e12] Pa");
  require(std::isfinite(c.max_initial_overlap) && c.max_initial_overlap >= 0.0 && c.max_initial_overlap < 1.0,
          "max_initial_overlap", c.max_initial_overlap, "it must lie in [0, 1) (fraction of the smaller radius)");
  require(std::isfinite(c.max_speed) && c.max_speed > 0.0, "max_speed", c.max_speed, "it must be > 0 m/s");
  require(c.energy_check_interval > 0, "energy_check_interval", double(c.energy_check_interval), "it must be > 0");
  require(c.threads >= 0 && c.threads <= kMaxThreads, "threads", c.threads,
          "it must lie in [0, " + std::to_string(kMaxThreads) + "] (0 = all available)");
  require(std::isfinite(c.restitution_reference_velocity) && c.restitution_reference_velocity >= 1e-6 &&
              c.restitution_reference_velocity <= 1e3,
          "restitution_reference_velocity", c.restitution_reference_velocity, "it must lie in [1e-6, 1e3] m/s");
  require(std::isfinite(c.bond_damping_ratio) && c.bond_damping_ratio >= 0.0 && c.bond_damping_ratio <= 1.0,
          "bond_damping_ratio", c.bond_damping_ratio, "it must lie in [0, 1]");
  require(std::isfinite(c.max_bond_radius_ratio) && c.max_bond_radius_ratio > 0.0 && c.max_bond_radius_ratio <= 1.0,
          "max_bond_radius_ratio", c.max_bond_radius_ratio, "it must lie in (0, 1]");
  require(std::isfinite(c.bond_formation_time) && c.bond_formation_time >= 0.0, "bond_formation_time",
          c.bond_formation_time, "it must be >= 0 s");
  require(std::isfinite(c.bond_formation_radius_ratio) && c.bond_formation_radius_ratio >= 0.0 &&
              c.bond_formation_radius_ratio <= 1.0,
          "bond_formation_radius_ratio", c.bond_formation_radius_ratio, "it must lie in [0, 1]");
  require(std::isfinite(c.bond_formation_strength_factor) && c.bond_formation_strength_factor > 0.0,
          "bond_formation_strength_factor", c.bond_formation_strength_factor, "it must be > 0");
  require(std::isfinite(c.sintering_growth_factor) && c.sintering_growth_factor >= 0.0 &&
              c.sintering_growth_factor <= 1e6,
          "sintering_growth_factor", c.sintering_growth_factor, "it must lie in [0, 1e6]");
  if (c.youngs_modulus != 0.0)
    require(std::isfinite(c.youngs_modulus) && c.youngs_modulus >= 1.0 && c.youngs_modulus <= 1e15, "youngs_modulus",
            c.youngs_modulus, "it must lie in [1, 1e15] Pa (or 0 for the ice law)");
  if (c.poisson_ratio != -1.0)
    require(std::isfinite(c.poisson_ratio) && c.poisson_ratio > -1.0 && c.poisson_ratio < 0.5,
            "poisson_ratio", c.poisson_ratio, "it must lie in (-1, 0.5) (or -1 for the ice law)");
  require(std::isfinite(c.skin) && (c.skin < 0.0 || c.skin > 0.0), "skin", c.skin,
          "it must be > 0 m (or negative for automatic)");

  nthreads_ = c.threads > 0 ? c.threads : auto_threads(sample.positions.size());
  time_scale_ = c.time_scale;
  if (c.skin > 0.0) {  // a skin beyond a few radii lists every pair: O(n^2) memory
    double rmax = 0.0;
    for (double r : sample.radii) rmax = std::max(rmax, r);
    require(c.skin <= 10.0 * rmax, "skin", c.skin, "it must be at most 10 grain radii (" + num(10.0 * rmax) + " m)");
  }

  // grains
  const std::size_t n = sample.radii.size();
  st_.resize(n);
  double rsum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = sample.radii[i];
    st_.pos[i] = sample.positions[i];
    st_.radius[i] = r;
    st_.mass[i] = c.density * 4.0 / 3.0 * kPi * r * r * r;
    st_.inv_mass[i] = 1.0 / st_.mass[i];
    st_.inertia[i] = 0.4 * st_.mass[i] * r * r;
    st_.inv_inertia[i] = 1.0 / st_.inertia[i];
    rsum += r;
  }
  mean_radius_ = rsum / double(n);
  skin_ = c.skin > 0.0 ? c.skin : 0.1 * mean_radius_;

  resolve_materials_();
  select_bond_kernel_();
  {
    const char* compaction = std::getenv("SNOWDEM_BOND_COMPACTION");  // off: tests compare against no compaction
    bond_compaction_ = !(compaction && std::string(compaction) == "off");
  }

  // bonds
  bonds_.reserve(sample.bonds.size());
  bond_history_.reserve(sample.bonds.size());
  {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::size_t> seen;
    for (std::size_t b = 0; b < sample.bonds.size(); ++b) {
      std::uint32_t i = sample.bonds[b][0], j = sample.bonds[b][1];
      if (i > j) std::swap(i, j);
      if (!seen.emplace(std::make_pair(i, j), b).second)
        throw std::invalid_argument("bonds[" + std::to_string(b) + "] = (" + std::to_string(i) + ", " +
                                    std::to_string(j) + ") repeats an earlier bond: each pair may be bonded once");
      Bond bd;
      bd.i = i;
      bd.j = j;
      bd.radius = sample.bond_radii[b];
      bd.set_length((st_.pos[j] - st_.pos[i]).norm());
      bd.set_lever(st_.radius[i], st_.radius[j]);
      bd.cap_radius = std::min(st_.radius[i], st_.radius[j]);
      if (!(bd.length > 0.0))
        throw std::invalid_argument("bonds[" + std::to_string(b) + "] joins two grains at the same position");
      bonds_.push_back(bd);
      bond_history_.emplace_back();
    }
  }
  rebuild_bond_topology_();
  nl_.build(st_.pos, st_.radius, skin_, bond_exclusion_, nthreads_);

  // unbonded pairs must not overlap beyond the allowed limit
  for (std::size_t k = 0; k < nl_.size(); ++k) {
    const std::uint32_t i = nl_.pi[k], j = nl_.pj[k];
    const double d = (st_.pos[j] - st_.pos[i]).norm();
    const double ov = st_.radius[i] + st_.radius[j] - d;
    const double rmin = std::min(st_.radius[i], st_.radius[j]);
    if (ov > c.max_initial_overlap * rmin)
      throw std::invalid_argument(
          "grains " + std::to_string(i) + " and " + std::to_string(j) + " overlap by " + num(ov) +
          " m = " + num(ov / rmin) + " of the smaller radius; allowed is max_initial_overlap = " +
          num(c.max_initial_overlap) + " (bonded pairs may overlap more)");
  }
  if (c.initial_overlap_plastic) {
    for (std::size_t k = 0; k < nl_.size(); ++k) {
      const std::uint32_t i = nl_.pi[k], j = nl_.pj[k];
      const double ov = st_.radius[i] + st_.radius[j] - (st_.pos[j] - st_.pos[i]).norm();
      if (ov > 0.0) nl_.hist[k].offset = ov;
    }
  }
  reset_pair_slots_();

  if (!(std::isfinite(pair_law_.hardness) && pair_law_.hardness > 0.0))
    throw std::invalid_argument("the contact hardness is " + num(pair_law_.hardness) +
                                " Pa: indentation_time and the ice hardness constants give no finite value");
  compute_critical_timestep_();
  if (!(std::isfinite(dt_crit_) && dt_crit_ > 0.0))
    throw std::invalid_argument("the stability limit of the time step is " + num(dt_crit_) + " s (" + dt_crit_mode_ +
                                "): the grain radii, density, youngs_modulus, poisson_ratio or the ice constants "
                                "give no finite, positive limit");
  set_dt(c.dt > 0.0 ? c.dt : c.timestep_fraction * dt_crit_, c.allow_unstable_timestep);
  dt_auto_ = !(c.dt > 0.0);
  evaluate_forces_();  // forces, contact flags and stored energies of the initial state
}

void System::resolve_materials_() {
  const SystemConfig& c = cfg_;
  const double T = c.temperature;
  const double E = c.youngs_modulus > 0.0 ? c.youngs_modulus : youngs_modulus(c.ice, T);
  const double nu = c.poisson_ratio != -1.0 ? c.poisson_ratio : poisson_ratio(c.ice, T);
  const double G = E / (2.0 * (1.0 + nu));
  ContactLawParams& p = pair_law_;
  p.kind = c.contact_law == "hertz" ? ContactLawKind::Hertz : ContactLawKind::Ice;
  // two grains of the same material
  p.E_star = E / (2.0 * (1.0 - nu * nu));
  p.G_star = G / (2.0 * (2.0 - nu));  // Mindlin 1/G* = 2 (2 - nu)/G for two grains of one material
  p.beta = hertz_beta_for_restitution(c.restitution);
  p.hardness = hardness(c.ice, c.indentation_time, T);
  p.tangential_spring_ratio =
      c.tangential_spring_ratio == -1.0 ? 2.0 * (1.0 - nu) / (2.0 - nu) : c.tangential_spring_ratio;
  p.tangential_damping_ratio = c.tangential_damping_ratio;
  p.friction_from_ice_law = c.ice_friction_law && p.kind == ContactLawKind::Ice;
  p.mu = p.kind == ContactLawKind::Ice && p.friction_from_ice_law ? c.ice.friction_max : c.friction;
  // eq. 5 collapsed to mu = K v^-c: contact pressure = hardness (plastic contact), sliding
  // length = mean grain diameter, T_c = melting point under that pressure.
  {
    const double pc = p.hardness;
    const double L = 2.0 * mean_radius_;
    const double Tc = melting_point(c.ice, c.physics.pressure_melting ? pc : 0.0);
    const double dT = std::max(Tc - T, 0.0);
    const IceParams& ip = c.ice;
    p.mu_exponent = ip.friction_c;
    p.mu_prefactor = ip.friction_C * std::pow(dT, ip.friction_a) * std::pow(pc, -ip.friction_b) *
                     std::pow(ip.thermal_conductivity * ip.density * ip.heat_capacity / L, ip.friction_c) *
                     std::pow(p.hardness, -ip.friction_d);
  }
  p.restitution_vc = c.ice.restitution_critical_velocity;
  p.restitution_qe = c.ice.restitution_quasi_elastic;
  p.inv_time_scale = 1.0 / time_scale_;

  BondLawParams& b = bond_law_;
  b.E = E;
  b.G = G;
  b.temperature = T;
  b.ice = c.ice;
  b.creep_uniaxial = c.ice.neck_creep_enhancement * uniaxial_creep_coefficient(c.ice, T);
  b.creep_shear = c.ice.neck_creep_enhancement * shear_creep_coefficient(c.ice, T);
  b.creep_activation = T < c.ice.creep_switch_temperature ? c.ice.creep_activation_cold
                                                          : c.ice.creep_activation_warm;
  b.integrator = c.creep_integrator == "exact" ? CreepIntegrator::Exact
               : c.creep_integrator == "implicit" ? CreepIntegrator::Implicit
                                                  : CreepIntegrator::Explicit;
  b.tensile_strength = c.tensile_strength;
  b.compressive_strength = c.compressive_strength;
  b.creep = c.physics.creep;
  b.growth = neck_growth_on_();
  b.fracture = c.physics.fracture;
  b.pressure_melting = c.physics.pressure_melting;
  b.rotation = c.physics.rotation;
  b.aging = c.physics.bond_aging;
  b.heal = c.physics.bond_formation;
  b.formation_time = c.bond_formation_time;
  b.formation_radius_ratio = c.bond_formation_radius_ratio;
  b.formation_strength_factor = c.bond_formation_strength_factor;
  b.growth_factor = c.sintering_growth_factor;
  b.inv_time_scale = 1.0 / time_scale_;
  b.max_radius_ratio = c.max_bond_radius_ratio;
  b.damping_ratio = c.bond_damping_ratio;
  b.nominal_fracture = c.fracture_criterion == "nominal";

  for (Wall& w : walls_) {
    // re-resolve walls against the (possibly new) time scale
    w.law.inv_time_scale = 1.0 / time_scale_;
  }
}

// Neck growth by pressure sintering runs when switched on with a non-zero growth factor (a
// factor of 0 must leave every radius exactly as it is, without a root of R^2 - h^2 per bond).
bool System::neck_growth_on_() const { return cfg_.physics.sintering_growth && cfg_.sintering_growth_factor > 0.0; }

void System::set_physics(const Physics& p) {
  cfg_.physics = p;
  bond_law_.creep = p.creep;
  bond_law_.growth = neck_growth_on_();
  bond_law_.fracture = p.fracture;
  bond_law_.pressure_melting = p.pressure_melting;
  bond_law_.rotation = p.rotation;
  bond_law_.aging = p.bond_aging;
  bond_law_.heal = p.bond_formation;
  refresh_stability_();
}

void System::set_local_damping(double a) {
  require(std::isfinite(a) && a >= 0.0 && a < 1.0, "local_damping", a, "it must lie in [0, 1)");
  cfg_.local_damping = a;
}

void System::set_gravity(const Vec3& g) {
  require(all_finite(g) && g.norm() <= 1e6, "gravity", g.norm(), "its magnitude must be finite and at most 1e6 m/s^2");
  cfg_.gravity = g;
  forces_valid_ = false;  // potential energy reference changes: the balance restarts
}

void System::set_time_scale(double S) {
  require(std::isfinite(S) && S >= 1.0 && S <= kMaxTimeScale, "time_scale", S, "it must lie in [1, 1e12] (1 = real time)");
  time_scale_ = S;
  pair_law_.inv_time_scale = 1.0 / S;
  bond_law_.inv_time_scale = 1.0 / S;
  for (Wall& w : walls_) w.law.inv_time_scale = 1.0 / S;
}

// ---------------------------------------------------------------------------------------
// time step

// Stability limit of explicit central-difference (velocity Verlet) integration: a mode of
// angular frequency w is stable for dt < 2 / w (e.g. O'Sullivan & Bray 2004). For each
// interaction present we take the stiffest two-body mode on the lightest grains:
//   contact / bond axial:  w^2 = k / m*,            m* = m_i m_j / (m_i + m_j)
//   tangential spring with grain rotation: w^2 = k_t (1/m_i + 1/m_j + l_i^2/I_i + l_j^2/I_j)
//   bond torsion, bending: w^2 = k_rot (1/I_i + 1/I_j)
// Hertz contacts have no fixed stiffness; their limit is the Rayleigh time step
// dt_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766) (as in DEcalioc's getRayleigh.m and YADE),
// which for ice grains is below the two-body limit of impacts up to ~20 m/s.
// The default step is timestep_fraction (0.2) of the limit, leaving room for grains with
// many contacts, whose highest network frequency exceeds the two-body one.
void System::compute_critical_timestep_() {
  const std::size_t n = st_.n;
  double dt = std::numeric_limits<double>::infinity();
  std::string mode = "none";
  auto consider = [&](double v, const std::string& m) {
    if (v < dt) { dt = v; mode = m; }
  };
  // lightest grain governs contacts
  std::size_t imin = 0;
  for (std::size_t i = 1; i < n; ++i)
    if (st_.mass[i] < st_.mass[imin]) imin = i;
  const double r = st_.radius[imin], m = st_.mass[imin], I = st_.inertia[imin];
  const SystemConfig& c = cfg_;
  const double E = bond_law_.E, G = bond_law_.G;
  const double nu = E / (2.0 * G) - 1.0;
  if (pair_law_.kind == ContactLawKind::Hertz) {
    const double Gp = G;
    consider(kPi * r * std::sqrt(c.density / Gp) / (0.1631 * nu + 0.8766), "Hertz contact (Rayleigh time step)");
  } else {
    // ice law: unloading stiffness at the reference impact speed, pair of lightest grains
    const double kl = kPi * 0.5 * r * pair_law_.hardness;
    const double e = ice_restitution_from(pair_law_, c.restitution_reference_velocity);
    const double ku = kl / (e * e);
    consider(2.0 * std::sqrt(0.5 * m / ku), "ice contact, normal (unloading stiffness)");
    if (pair_law_.tangential_spring_ratio > 0.0 && c.physics.rotation) {
      const double kt = pair_law_.tangential_spring_ratio * kl;
      const double inv = 2.0 / m + 2.0 * r * r / I;
      consider(2.0 / std::sqrt(kt * inv), "ice contact, tangential spring with rotation");
    }
  }
  for (const Wall& w : walls_) {
    if (w.law.kind == ContactLawKind::Ice) {
      const double kl = kPi * r * w.law.hardness;
      const double e = ice_restitution_from(w.law, c.restitution_reference_velocity);
      consider(2.0 * std::sqrt(m * e * e / kl), "ice contact with wall '" + w.name + "'");
    }
  }
  for (std::size_t k = 0; k < bonds_.size(); ++k) {
    if (!bonds_.intact(k)) continue;
    const Bond b = bonds_.get(k);
    const std::uint32_t i = b.i, j = b.j;
    const double mi = st_.mass[i], mj = st_.mass[j];
    const double Ii = st_.inertia[i], Ij = st_.inertia[j];
    const double rb = b.radius, L = b.length;
    const double kn = E * bond_area(rb) / L;
    const double ks = G * bond_area(rb) / L;
    const double mstar = mi * mj / (mi + mj);
    consider(2.0 * std::sqrt(mstar / kn), "bond, axial");
    const double li = L * st_.radius[i] / (st_.radius[i] + st_.radius[j]), lj = L - li;
    double inv_s = 1.0 / mi + 1.0 / mj;
    if (c.physics.rotation) inv_s += li * li / Ii + lj * lj / Ij;
    consider(2.0 / std::sqrt(ks * inv_s), c.physics.rotation ? "bond, shear with rotation" : "bond, shear");
    if (c.physics.rotation) {
      const double kt = G * bond_polar(rb) / L;
      const double kb = E * bond_inertia(rb) / L;
      const double invI = 1.0 / Ii + 1.0 / Ij;
      consider(2.0 / std::sqrt(kt * invI), "bond, torsion");
      consider(2.0 / std::sqrt(kb * invI), "bond, bending");
    }
  }
  dt_crit_ = dt;
  dt_crit_mode_ = mode;
}

void System::set_user_dt(double dt, bool allow_unstable) {
  set_dt(dt, allow_unstable);
  dt_auto_ = false;
}

void System::set_dt(double dt, bool allow_unstable) {
  require(std::isfinite(dt) && dt > 0.0, "dt", dt, "the time step must be a finite number > 0 s");
  if (dt > dt_crit_ && !allow_unstable)
    throw std::invalid_argument(
        "dt = " + num(dt) + " s is above the stability limit critical_timestep() = " + num(dt_crit_) +
        " s (set by " + dt_crit_mode_ + "): choose dt <= " + num(dt_crit_) +
        " s (the default is " + num(cfg_.timestep_fraction) +
        " of it), or pass allow_unstable_timestep=True to run anyway");
  dt_ = dt;
}

// ---------------------------------------------------------------------------------------
// walls

int System::add_plane(const Vec3& point, const Vec3& normal, const Vec3& velocity,
                      const WallMaterial& mat, const std::string& name) {
  require(all_finite(point), "point", point.norm(), "the wall point must be finite (m)");
  require(all_finite(velocity), "velocity", velocity.norm(), "the wall velocity must be finite (m/s)");
  require(all_finite(normal) && normal.norm() > 0.0, "normal", normal.norm(), "the normal must be a non-zero vector");
  Wall w;
  w.kind = WallKind::Plane;
  w.name = name.empty() ? "plane" + std::to_string(walls_.size()) : name;
  w.point = point;
  w.normal = normal.normalized();
  w.velocity = velocity;
  w.material = mat;
  // grains must be on the normal side, not cut by the plane beyond the allowed overlap
  for (std::size_t i = 0; i < st_.n; ++i) {
    const double d = (st_.pos[i] - w.point).dot(w.normal);
    const double ov = st_.radius[i] - d;
    if (ov > cfg_.max_initial_overlap * st_.radius[i])
      throw std::invalid_argument("wall '" + w.name + "' cuts into the sample: grain " + std::to_string(i) +
                                  " lies " + num(d) + " m from the plane (radius " + num(st_.radius[i]) +
                                  " m); place the plane outside the grains (overlap at most max_initial_overlap = " +
                                  num(cfg_.max_initial_overlap) + " of a radius)");
  }
  check_material(mat);  // before the wall joins the list: a refused wall must leave no trace
  walls_.push_back(w);
  try {
    attach_wall_(walls_.back());
  } catch (...) {
    remove_last_wall();
    throw;
  }
  return static_cast<int>(walls_.size()) - 1;
}

int System::add_cylinder(const Vec3& point, const Vec3& axis, double radius, const WallMaterial& mat,
                         const std::string& name) {
  require(all_finite(point), "point", point.norm(), "the axis point must be finite (m)");
  require(all_finite(axis) && axis.norm() > 0.0, "axis", axis.norm(), "the axis must be a non-zero vector");
  require(std::isfinite(radius) && radius > 0.0, "radius", radius, "the cylinder radius must be > 0 m");
  Wall w;
  w.kind = WallKind::Cylinder;
  w.name = name.empty() ? "cylinder" + std::to_string(walls_.size()) : name;
  w.point = point;
  w.normal = axis.normalized();
  w.radius = radius;
  for (std::size_t i = 0; i < st_.n; ++i) {
    double ov, lever;
    Vec3 nn;
    wall_geometry(w, st_.pos[i], st_.radius[i], ov, nn, lever);
    if (ov > cfg_.max_initial_overlap * st_.radius[i])
      throw std::invalid_argument("cylinder '" + w.name + "' of radius " + num(radius) + " m does not contain grain " +
                                  std::to_string(i) + " (it sticks out by " + num(ov) +
                                  " m); the radius must exceed every grain's distance from the axis plus its radius");
  }
  w.material = mat;
  check_material(mat);  // before the wall joins the list: a refused wall must leave no trace
  walls_.push_back(w);
  const int k = static_cast<int>(walls_.size()) - 1;
  try {
    attach_wall_(walls_.back());
  } catch (...) {
    remove_last_wall();
    throw;
  }
  return k;
}

// Resolve a new wall's contact law from its material (grain vs. wall), then refresh the
// neighbour data and the stability limit.

void System::attach_wall_(Wall& w) {
  const WallMaterial& mat = w.material;
  check_material(mat);
  const bool rigid = !(mat.youngs_modulus > 0.0) || !std::isfinite(mat.youngs_modulus);
  w.law = pair_law_;
  const double E = bond_law_.E, G = bond_law_.G, nu = E / (2.0 * G) - 1.0;
  const double inv_E = (1.0 - nu * nu) / E +
                       (rigid ? 0.0 : (1.0 - mat.poisson_ratio * mat.poisson_ratio) / mat.youngs_modulus);
  const double Gw = rigid ? 0.0 : mat.youngs_modulus / (2.0 * (1.0 + mat.poisson_ratio));
  // Mindlin: 1/G* = (2 - nu_1)/G_1 + (2 - nu_2)/G_2
  const double inv_G = (2.0 - nu) / G + (rigid ? 0.0 : (2.0 - mat.poisson_ratio) / Gw);
  w.law.E_star = 1.0 / inv_E;
  w.law.G_star = 1.0 / inv_G;
  w.law.beta = hertz_beta_for_restitution(mat.restitution);
  w.law.friction_from_ice_law = false;  // grain-wall friction is a property of the wall
  w.law.mu = mat.friction;
  w.hist.assign(st_.n, ContactHistory());
  if (cfg_.initial_overlap_plastic) {
    // grains that touch the new wall start at zero force (see SystemConfig)
    for (std::size_t i = 0; i < st_.n; ++i) {
      double ov, lever;
      Vec3 nn;
      wall_geometry(w, st_.pos[i], st_.radius[i], ov, nn, lever);
      if (ov > 0.0) w.hist[i].offset = ov;
    }
  }
  rebuild_neighbors();
  compute_critical_timestep_();
  if (dt_ > dt_crit_ && !cfg_.allow_unstable_timestep) set_dt(cfg_.timestep_fraction * dt_crit_, false);
  evaluate_forces_();
}

void System::remove_last_wall() {
  if (walls_.empty()) return;
  walls_.pop_back();
  rebuild_neighbors();
  compute_critical_timestep_();
  evaluate_forces_();
}

Wall& System::wall(int k) {
  if (k < 0 || k >= wall_count())
    throw std::out_of_range("wall index " + std::to_string(k) + " is out of range [0, " +
                            std::to_string(wall_count()) + ")");
  return walls_[k];
}
const Wall& System::wall(int k) const { return const_cast<System*>(this)->wall(k); }

void System::set_wall_velocity(int k, const Vec3& v) {
  require(all_finite(v), "velocity", v.norm(), "the wall velocity must be finite (m/s)");
  wall(k).velocity = v;
}

// Forces of the current state without advancing any history: the force kernels integrate
// tangential, bond and creep increments over their time step, so they run with a zero-length
// step here.
void System::evaluate_forces_() {
  note_external_loads();  // called from outside a step too (construction, walls added)
  const double keep = dt_;
  dt_ = 0.0;
  compute_forces_();
  dt_ = keep;
  forces_valid_ = true;
  energy_ref_set_ = false;  // the state was set from outside: the balance starts again
}

void System::set_fixed(std::size_t i, bool fixed) {
  if (i >= st_.n)
    throw std::out_of_range("grain index " + std::to_string(i) + " is out of range [0, " + std::to_string(st_.n) + ")");
  st_.fixed[i] = fixed ? 1 : 0;
  st_.inv_mass[i] = fixed ? 0.0 : 1.0 / st_.mass[i];
  st_.inv_inertia[i] = fixed ? 0.0 : 1.0 / st_.inertia[i];
}

// ---------------------------------------------------------------------------------------
// topology

void System::rebuild_bond_topology_() {
  const std::size_t n = st_.n, nb = bonds_.size();
  // bonds appended (the sample's, or formed) take the next lasting indices: the ids are a
  // permutation of [0, nb) (bond_order.cpp)
  for (std::size_t k = bond_id_.size(); k < nb; ++k) bond_id_.push_back(static_cast<std::uint32_t>(k));
  auto build = [&](Csr& c, bool first) {
    c.first.assign(n + 1, 0);
    for (std::size_t k = 0; k < nb; ++k) ++c.first[(first ? bonds_.first(k) : bonds_.second(k)) + 1];
    for (std::size_t p = 0; p < n; ++p) c.first[p + 1] += c.first[p];
    c.items.assign(nb, 0);
    std::vector<std::uint32_t> fill(c.first.begin(), c.first.end() - 1);
    for (std::size_t k = 0; k < nb; ++k) c.items[fill[first ? bonds_.first(k) : bonds_.second(k)]++] = static_cast<std::uint32_t>(k);
  };
  build(bond_first_, true);
  build(bond_second_, false);
  // exclusion rows: partner j > i of every bonded pair (intact or broken), sorted
  bond_exclusion_.first.assign(n + 1, 0);
  for (std::size_t k = 0; k < nb; ++k) ++bond_exclusion_.first[bonds_.first(k) + 1];
  for (std::size_t p = 0; p < n; ++p) bond_exclusion_.first[p + 1] += bond_exclusion_.first[p];
  bond_exclusion_.items.assign(nb, 0);
  {
    std::vector<std::uint32_t> fill(bond_exclusion_.first.begin(), bond_exclusion_.first.end() - 1);
    for (std::size_t k = 0; k < nb; ++k) bond_exclusion_.items[fill[bonds_.first(k)]++] = bonds_.second(k);
  }
  for (std::size_t p = 0; p < n; ++p)
    std::sort(bond_exclusion_.items.begin() + bond_exclusion_.first[p],
              bond_exclusion_.items.begin() + bond_exclusion_.first[p + 1]);
  // keep the slots of existing bonds (bonds formed during a step append); new bonds' slots are
  // zeros (where the padding rows were before), and the two padding rows go after the last bond
  const std::size_t kept = std::min(nb, bond_F_.size() >= 2 ? bond_F_.size() - 2 : std::size_t(0));
  bond_F_.resize(nb + 2);
  bond_Ti_.resize(nb + 2);
  bond_Tj_.resize(nb + 2);
  for (std::size_t k = kept; k < nb; ++k) {
    bond_F_[k].setZero();
    bond_Ti_[k].setZero();
    bond_Tj_[k].setZero();
  }
  index_bond_gather_slots_();
}

// The gather's fixed slots (system.hpp, bond_gather_slots_): each grain's first kGatherSlots bonds as
// first grain and as second grain, the rest padded with the rows that add nothing -- bond row nb
// (-0.0 everywhere: x + -0.0 == x for every x, signed zeros included) for the sums F += F_b,
// T += Ti_b, and row nb + 1 (+0.0 force, since x - +0.0 == x; -0.0 torque) for F -= F_b, T += Tj_b.
// The sums keep their order, so the forces are bit-identical to the plain loops'. Used where there
// are bonds enough to fill the slots (environment SNOWDEM_GATHER_SLOTS = on | off overrides, for tests).
void System::index_bond_gather_slots_() {
  const std::size_t n = st_.n, nb = bonds_.size();
  const Vec3 minus_zero(-0.0, -0.0, -0.0);
  bond_F_[nb] = minus_zero;
  bond_Ti_[nb] = minus_zero;
  bond_Tj_[nb] = minus_zero;
  bond_F_[nb + 1] = Vec3::Zero();
  bond_Ti_[nb + 1] = minus_zero;
  bond_Tj_[nb + 1] = minus_zero;
  // measured (benchmarks/README.md, session 11): x1.06-1.11 from 1 to 2.8 bonds per grain, x1.035-1.065
  // at 5, x1.00 at 0.5, x0.86 with none (six padding rows per grain for nothing)
  const char* want = std::getenv("SNOWDEM_GATHER_SLOTS");
  const std::string w = want ? want : "auto";
  gather_slots_ = w == "on" || (w != "off" && 4 * nb >= n && nb > 0);
  if (!gather_slots_) {
    bond_gather_slots_.clear();
    return;
  }
  const std::size_t K = kGatherSlots;
  bond_gather_slots_.assign(2 * K * n, 0);
  for (std::size_t p = 0; p < n; ++p) {
    std::uint32_t* slot = bond_gather_slots_.data() + 2 * K * p;
    for (std::size_t s = 0; s < K; ++s) {
      const std::size_t q1 = bond_first_.first[p] + s, q2 = bond_second_.first[p] + s;
      slot[s] = q1 < bond_first_.first[p + 1] ? bond_first_.items[q1] : static_cast<std::uint32_t>(nb);
      slot[K + s] = q2 < bond_second_.first[p + 1] ? bond_second_.items[q2] : static_cast<std::uint32_t>(nb + 1);
    }
  }
}

// Bonds formed or grown: recompute the stability limit. An automatic time step follows it
// down (counted in timestep_reductions()); a time step the user fixed is kept, and a run
// whose fixed step became unstable stops with a clear error.
void System::refresh_stability_() {
  compute_critical_timestep_();
  if (dt_auto_) {
    if (dt_ > cfg_.timestep_fraction * dt_crit_ * (1.0 + 1e-12)) {
      dt_ = cfg_.timestep_fraction * dt_crit_;
      ++dt_reductions_;
    }
  } else if (dt_ > dt_crit_ && !cfg_.allow_unstable_timestep) {
    throw NumericalInstability("at step " + std::to_string(step_) + " the bonds grew stiffer: dt = " + num(dt_) +
                               " s is now above the stability limit " + num(dt_crit_) + " s (" + dt_crit_mode_ +
                               "). Likely cause: neck growth or new bonds; use the automatic time step or a smaller dt.");
  }
}

bool System::needs_rebuild_(double dmax) const {
  if (2.0 * dmax > skin_) return true;
  for (const Wall& w : walls_)
    if (dmax + w.displacement.norm() > skin_) return true;
  return false;
}

void System::rebuild_neighbors() {
  if (bonds_need_compaction_()) compact_bonds_();
  nl_.build(st_.pos, st_.radius, skin_, bond_exclusion_, nthreads_);
  reset_pair_slots_();
  wall_slots_valid_ = false;  // the candidates change below
  for (Wall& w : walls_) {
    w.displacement.setZero();
    w.candidates.clear();
    for (std::size_t i = 0; i < st_.n; ++i) {
      double ov, lever;
      Vec3 nn;
      wall_geometry(w, st_.pos[i], st_.radius[i], ov, nn, lever);
      if (ov > -skin_) w.candidates.push_back(static_cast<std::uint32_t>(i));
      else w.hist[i] = ContactHistory();
    }
  }
}

// ---------------------------------------------------------------------------------------
// stepping

void System::run(long steps) {
  require(steps >= 0, "steps", double(steps), "it must be >= 0");
  note_external_loads();
  for (long s = 0; s < steps; ++s) step_with_noted_loads(s + 1 < steps);
}

void System::note_external_loads() {
  external_loads_ = false;
  for (std::size_t i = 0; i < st_.n && !external_loads_; ++i)
    external_loads_ = !(st_.ext_force[i].isZero(0.0) && st_.ext_torque[i].isZero(0.0));
}

// The first half kick and drift of the grains [begin, end), the orientations, and the chunk's
// partial sums (the largest coordinate, the displacement since the last neighbour build, the
// applied loads' work): in the step's own pass, or ahead in the previous step's gather.
void System::drift_chunk_(double h, std::size_t begin, std::size_t end, StepPartial& p) {
  const bool track = nl_.ref_pos.size() == st_.n, loads = external_loads_, rot = cfg_.physics.rotation;
  if (loads) drift_grains_choose_<true>(track, rot, h, begin, end, p);
  else drift_grains_choose_<false>(track, rot, h, begin, end, p);
  if (rot && cfg_.track_orientations)
    advance_orientations(st_.quat.data() + 4 * begin, st_.angvel[begin].data(), end - begin, h);
  p.drifted = true;
}

// The loop of drift_chunk_, with the displacement's tracking (kTrack), the rotation (kRot) and
// the applied loads' work (kLoads) chosen at compile time, and the largest coordinate a plain
// running max beside a NaN probe (the coordinates' sum: NaN if any is; inf - inf counts too,
// which costs only a scan that finds nothing). The largest coordinate and displacement only feed
// decisions (the domain check, the neighbour rebuild) and come out the same for finite grains;
// the state's arithmetic is as before, operation by operation.
template <bool kTrack, bool kRot, bool kLoads>
void System::drift_grains_(double h, std::size_t begin, std::size_t end, StepPartial& p) {
  // raw pointers, so that the stores through them do not make the compiler reload every
  // array's address from the System at each grain
  Vec3* __restrict pos = st_.pos.data();
  Vec3* __restrict vel = st_.vel.data();
  Vec3* __restrict w = st_.angvel.data();
  const Vec3* __restrict F = st_.force.data();
  const Vec3* __restrict torque = st_.torque.data();
  const Vec3* __restrict ref = nl_.ref_pos.data();
  const Vec3* __restrict F_ext = st_.ext_force.data();
  const Vec3* __restrict T_ext = st_.ext_torque.data();
  const double* __restrict inv_m = st_.inv_mass.data();
  const double* __restrict inv_I = st_.inv_inertia.data();
  const double dt = dt_;
  double max_coordinate = 0.0, max_displacement2 = 0.0, probe = 0.0, work = 0.0;
  for (std::size_t i = begin; i < end; ++i) {
    vel[i] += h * inv_m[i] * F[i];
    pos[i] += dt * vel[i];
    const Vec3& x = pos[i];
    max_coordinate = std::max(max_coordinate, std::max(std::fabs(x[0]), std::max(std::fabs(x[1]), std::fabs(x[2]))));
    probe += x[0] + x[1] + x[2];
    if (kTrack) max_displacement2 = std::max(max_displacement2, (x - ref[i]).squaredNorm());
    if (kLoads) work += dt * (F_ext[i].dot(vel[i]) + T_ext[i].dot(w[i]));  // the spin before its kick
    if (kRot) w[i] += h * inv_I[i] * torque[i];
    else w[i].setZero();  // without rotation, spins are not part of the model
  }
  p = StepPartial();
  p.max_coordinate = std::isnan(probe) ? std::numeric_limits<double>::infinity() : max_coordinate;
  p.max_displacement2 = max_displacement2;
  p.external_work = work;
}

void System::step_with_noted_loads(bool drift_next) {
  if (!forces_valid_) evaluate_forces_();
  if (!energy_ref_set_) check_energy_();  // reference of the energy balance
  const std::size_t n = st_.n;
  const double h = 0.5 * dt_;
  // first half kick and drift, orientations, and the displacement since the last neighbour
  // build: one pass (one parallel region) over the grains in chunks balanced between the threads
  // as they go (chunks.hpp), each chunk's partial sums in its own slot, combined in chunk order
  // afterwards (the same for any thread count) -- unless the previous step's gather did it
  // ahead (drift_next), where only a chunk it left out (a non-finite one) is drifted here
  const bool ahead = drifted_ahead_;
  drifted_ahead_ = false;
  if (ahead) {
    for (std::size_t c = 0; c < step_partials_.size(); ++c)
      if (!step_partials_[c].drifted) {  // the chunks of the gather that drifted the rest
        std::size_t begin, end;
        grain_chunks_.range(c, begin, end);
        drift_chunk_(h, begin, end, step_partials_[c]);
      }
  } else {
    grain_chunks_.reset(n, kGrainChunk, nthreads_);
    step_partials_.assign(grain_chunks_.chunks(), StepPartial());
    parallel_region(nthreads_, [&] {
      const int t = thread_id();
      std::size_t c, begin, end;
      while (grain_chunks_.next(t, c, begin, end)) drift_chunk_(h, begin, end, step_partials_[c]);
    });
  }
  const bool track = nl_.ref_pos.size() == n;
  double ext_work = 0.0, pmax = 0.0, disp2 = track ? 0.0 : std::numeric_limits<double>::infinity();
  for (const StepPartial& p : step_partials_) {
    ext_work += p.external_work;
    if (!(p.max_coordinate <= pmax)) pmax = p.max_coordinate;
    disp2 = std::max(disp2, p.max_displacement2);
  }
  ledger_.external_work += ext_work;
  for (Wall& w : walls_) {
    w.point += dt_ * w.velocity;
    w.displacement += dt_ * w.velocity;
  }
  // before the neighbour grid sees them: a grain thrown out of any sensible domain (or NaN)
  if (!(pmax <= 10.0 * kMaxCoordinate)) {
    for (std::size_t i = 0; i < n; ++i) {
      if (!all_finite(st_.pos[i]))
        blow_up_("grain " + std::to_string(i) + " has a non-finite position (velocity " +
                 (all_finite(st_.vel[i]) ? "finite" : "non-finite") + ")");
      if (!(st_.pos[i].cwiseAbs().maxCoeff() <= 10.0 * kMaxCoordinate))
        blow_up_("grain " + std::to_string(i) + " left the domain (a coordinate beyond " + num(10.0 * kMaxCoordinate) +
                 " m)");
    }
  }
  if (needs_rebuild_(std::sqrt(disp2))) rebuild_neighbors();

  // forces, then the second half kick and the health figures, in the gather's pass, and the
  // next step's drift with them unless the caller stops after this step or the energy check
  // below needs the velocities of this step's end (it may also change the time step)
  const bool fuse = drift_next && (step_ + 1) % cfg_.energy_check_interval != 0;
  const GatherSums health = compute_forces_(true, h, fuse);
  drifted_ahead_ = fuse;
  ++step_;
  time_ += dt_;
  physical_time_ += dt_ * time_scale_;
  check_health_(health.vmax2, health.bad == 0);
  if (step_ % cfg_.energy_check_interval == 0) {
    check_energy_();
    if (cfg_.physics.bond_aging || (cfg_.physics.sintering_growth && cfg_.physics.creep)) refresh_stability_();
  }
}

// ---------------------------------------------------------------------------------------
// health

void System::blow_up_(const std::string& what) const {
  std::string cause;
  if (dt_ > 0.5 * dt_crit_)
    cause = "the time step is close to or above the stability limit (dt = " + num(dt_) +
            " s, critical " + num(dt_crit_) + " s from " + dt_crit_mode_ + "); reduce dt";
  else
    cause = "a stiffness grew beyond what the time step resolves (bond growth, deep overlaps) or a wall moves "
            "too fast for the time step; check time_scale (" + num(time_scale_) +
            ") and the loading rate, or reduce dt (now " + num(dt_) + " s, critical " + num(dt_crit_) + " s)";
  throw NumericalInstability("numerical blow-up at step " + std::to_string(step_) + " (time " + num(time_) +
                             " s, dt = " + num(dt_) + " s): " + what + ". Likely cause: " + cause + ".");
}

void System::check_health_(double vmax2, bool finite) {
  if (!finite) {
    for (std::size_t i = 0; i < st_.n; ++i)
      if (!all_finite(st_.pos[i]) || !all_finite(st_.vel[i]) || !all_finite(st_.angvel[i]))
        blow_up_("grain " + std::to_string(i) + " has a non-finite position or velocity (NaN/inf)");
  }
  if (vmax2 > cfg_.max_speed * cfg_.max_speed) {
    std::size_t imax = 0;
    for (std::size_t i = 1; i < st_.n; ++i)
      if (st_.vel[i].squaredNorm() > st_.vel[imax].squaredNorm()) imax = i;
    blow_up_("grain " + std::to_string(imax) + " moves at " + num(std::sqrt(vmax2)) +
             " m/s, above max_speed = " + num(cfg_.max_speed) + " m/s");
  }
}

double System::total_energy_balance_() const {
  return kinetic_translational() + kinetic_rotational() + gravitational() + stored_contacts() +
         stored_bonds() + ledger_.dissipated() - ledger_.wall_work - ledger_.external_work;
}

// Energy cannot appear from nowhere: the balance (kinetic + potential + stored + dissipated
// - work of the walls) stays constant up to integration error. A growth beyond the largest
// energy scale seen so far means an instability.
void System::check_energy_() {
  const double Ek = kinetic_translational() + kinetic_rotational();
  const double Es = stored_contacts() + stored_bonds();
  const double bal = Ek + gravitational() + Es + ledger_.dissipated() - ledger_.wall_work - ledger_.external_work;
  const double scale = Ek + Es + ledger_.dissipated() + std::fabs(ledger_.wall_work) + std::fabs(ledger_.external_work);
  if (!energy_ref_set_) {
    energy_ref_ = bal;
    energy_scale_ = scale;
    energy_ref_set_ = true;
    return;
  }
  energy_scale_ = std::max(energy_scale_, scale);
  const double grav_scale = std::fabs(gravitational()) * 1e-9;
  if (!std::isfinite(bal) || bal - energy_ref_ > 1.0 * energy_scale_ + grav_scale + 1e-300)
    blow_up_("the energy balance grew by " + num(bal - energy_ref_) + " J, more than the largest energy in play (" +
             num(energy_scale_) + " J)");
}

// ---------------------------------------------------------------------------------------
// memory

namespace {
template <class T> std::size_t bytes(const std::vector<T>& v) { return v.capacity() * sizeof(T); }
std::size_t bytes(const Csr& c) { return bytes(c.first) + bytes(c.items); }
}  // namespace

std::size_t System::memory_bytes() const {
  std::size_t b = bytes(st_.pos) + bytes(st_.vel) + bytes(st_.angvel) + bytes(st_.force) + bytes(st_.torque) +
                  bytes(st_.ext_force) + bytes(st_.ext_torque) + bytes(st_.fixed) + bytes(st_.quat) +
                  bytes(st_.radius) + bytes(st_.mass) + bytes(st_.inv_mass) + bytes(st_.inertia) +
                  bytes(st_.inv_inertia);
  b += bytes(nl_.pi) + bytes(nl_.pj) + bytes(nl_.first) + bytes(nl_.as_second) + bytes(nl_.hist) + bytes(nl_.ref_pos);
  b += bonds_.memory_bytes() + bytes(bond_history_) + bytes(bond_id_) + bytes(bond_first_) + bytes(bond_second_) + bytes(bond_exclusion_);
  b += bytes(pair_F_) + bytes(pair_Ti_) + bytes(pair_Tj_) + bytes(pair_live_) + bytes(pair_dissipation_);
  b += bytes(bond_F_) + bytes(bond_Ti_) + bytes(bond_Tj_) + bytes(bond_gather_slots_);
  b += bytes(bond_mode_);
  b += bytes(wall_F_) + bytes(wall_T_) + bytes(wall_live_) + bytes(wall_slots_) + bytes(wall_dissipation_) +
       bytes(wall_chunk_first_) + bytes(step_partials_);
  for (const Wall& w : walls_) b += bytes(w.hist) + bytes(w.candidates);
  return b;
}

// ---------------------------------------------------------------------------------------
// energies

double System::kinetic_translational() const {
  double e = 0.0;
  for (std::size_t i = 0; i < st_.n; ++i) e += 0.5 * st_.mass[i] * st_.vel[i].squaredNorm();
  return e;
}
double System::kinetic_rotational() const {
  double e = 0.0;
  for (std::size_t i = 0; i < st_.n; ++i) e += 0.5 * st_.inertia[i] * st_.angvel[i].squaredNorm();
  return e;
}
double System::gravitational() const {
  double e = 0.0;
  for (std::size_t i = 0; i < st_.n; ++i) e -= st_.mass[i] * cfg_.gravity.dot(st_.pos[i]);
  return e;
}

long System::contact_count() const {
  long c = 0;
  for (const ContactHistory& h : nl_.hist)
    if ((h.flags & ContactHistory::kTouching) && !(h.flags & ContactHistory::kBonded)) ++c;
  for (std::size_t k = 0; k < bonds_.size(); ++k)
    if (!bonds_.intact(k) && (bond_history_[k].contact.flags & ContactHistory::kTouching)) ++c;
  return c;
}

BondCounts System::bond_counts() const {
  BondCounts c;
  for (std::size_t k = 0; k < bonds_.size(); ++k) (bonds_.intact(k) ? c.intact : c.broken)++;
  c.formed = bonds_formed_;
  c.healed = bonds_healed_;
  return c;
}

}  // namespace snowdem

// Plate-driven compression (see loader.hpp).
#include "snowdem/loader.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace snowdem {

namespace {
std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}
}  // namespace

Loader::Loader(System& sys, const std::string& mode, double strain_rate, const Vec3& centre, double radius,
               const WallMaterial& plate, const WallMaterial& cylinder, double z_bottom, double z_top)
    : sys_(sys), mode_(mode) {
  if (mode != "unconfined" && mode != "confined")
    throw std::invalid_argument("mode = '" + mode + "' is not known: choose 'unconfined' or 'confined'");
  if (!(std::isfinite(strain_rate) && strain_rate > 0.0 && strain_rate <= 1e6))
    throw std::invalid_argument("strain_rate = " + num(strain_rate) + " 1/s is not allowed: it must lie in (0, 1e6]");
  if (!(std::isfinite(radius) && radius >= kMinGrainRadius && radius <= kMaxCoordinate))
    throw std::invalid_argument("radius = " + num(radius) + " m is not allowed: it must lie in [" +
                                num(kMinGrainRadius) + ", " + num(kMaxCoordinate) + "] m");
  if (!all_finite(centre))
    throw std::invalid_argument("centre = (" + num(centre.x()) + ", " + num(centre.y()) + ", " + num(centre.z()) +
                                ") m is not allowed: it must be finite");
  for (double z : {z_bottom, z_top})
    if (!std::isnan(z) && !(std::fabs(z) <= kMaxCoordinate))
      throw std::invalid_argument("z_bottom = " + num(z_bottom) + " m, z_top = " + num(z_top) + " m: each must lie in [-" +
                                  num(kMaxCoordinate) + ", " + num(kMaxCoordinate) +
                                  "] m, or be NaN for the lowest / highest grain surface");
  const ParticleState& st = sys.state();
  double zlo = 1e300, zhi = -1e300;
  for (std::size_t i = 0; i < st.n; ++i) {
    zlo = std::min(zlo, st.pos[i].z() - st.radius[i]);
    zhi = std::max(zhi, st.pos[i].z() + st.radius[i]);
    mass_ += st.mass[i];
  }
  if (std::isfinite(z_bottom)) zlo = z_bottom;
  if (std::isfinite(z_top)) zhi = z_top;
  if (!(zhi > zlo))
    throw std::invalid_argument("z_top = " + num(zhi) + " m must lie above z_bottom = " + num(zlo) + " m");
  if (!(zhi - zlo >= kMinGrainRadius))
    throw std::invalid_argument("z_top = " + num(zhi) + " m must lie at least " + num(kMinGrainRadius) +
                                " m above z_bottom = " + num(zlo) + " m");
  H0_ = zhi - zlo;
  radius_ = radius;
  A0_ = kPi * radius * radius;
  rho0_ = mass_ / (A0_ * H0_);
  z_top0_ = zhi;
  // a refused wall names what the caller gave: z_bottom / z_top, radius, plate or cylinder material
  // (and leaves the System as it was: walls added before the refusal are removed again)
  const int walls_before = sys.wall_count();
  const auto place = [&](const std::string& what, const auto& add) {
    try {
      return add();
    } catch (const std::invalid_argument& e) {
      while (sys.wall_count() > walls_before) sys.remove_last_wall();
      throw std::invalid_argument(what + ": " + e.what());
    }
  };
  bottom_ = place("z_bottom = " + num(zlo) + " m (plate material)", [&] {
    return sys.add_plane(Vec3(centre.x(), centre.y(), zlo), Vec3(0, 0, 1), Vec3::Zero(), plate, "bottom plate");
  });
  top_ = place("z_top = " + num(zhi) + " m (plate material)", [&] {
    return sys.add_plane(Vec3(centre.x(), centre.y(), zhi), Vec3(0, 0, -1), Vec3::Zero(), plate, "top plate");
  });
  if (mode == "confined")
    cyl_ = place("radius = " + num(radius) + " m (cylinder material)", [&] {
      return sys.add_cylinder(Vec3(centre.x(), centre.y(), zlo), Vec3(0, 0, 1), radius, cylinder, "cylinder");
    });
  set_strain_rate(strain_rate);
}

void Loader::set_strain_rate(double strain_rate) {
  if (!(std::isfinite(strain_rate) && strain_rate > 0.0 && strain_rate <= 1e6))
    throw std::invalid_argument("strain_rate = " + num(strain_rate) + " 1/s is not allowed: it must lie in (0, 1e6]");
  strain_rate_ = strain_rate;
  apply_velocity_();
}

void Loader::set_ramp_strain(double ramp) {
  if (!(std::isfinite(ramp) && ramp >= 0.0 && ramp < 0.5))
    throw std::invalid_argument("ramp_strain = " + num(ramp) + " is not allowed: it must lie in [0, 0.5)");
  ramp_strain_ = ramp;
  apply_velocity_();
}

// Simulation velocity of the top plate: physical rate times the time scale, ramped up from
// rest over ramp_strain (reached at t = 2 ramp_strain / rate, so the ramp covers that strain).
void Loader::apply_velocity_() {
  const double v = strain_rate_ * H0_ * sys_.time_scale();
  double f = 1.0;
  if (ramp_strain_ > 0.0) {
    const double t_ramp = 2.0 * ramp_strain_ * H0_ / v;
    f = std::min(1.0, elapsed_ / t_ramp);
  }
  sys_.set_wall_velocity(top_, Vec3(0, 0, -v * f));
}

double Loader::strain() const { return (z_top0_ - sys_.wall(top_).point.z()) / H0_; }

void Loader::advance_to_strain(double target) {
  while (!advance_towards(target, 1000000)) {
  }
}

bool Loader::advance_towards(double target, long max_steps) {
  if (!(std::isfinite(target) && target >= 0.0 && target < 1.0))
    throw std::invalid_argument("strain = " + num(target) + " is not allowed: it must lie in [0, 1)");
  set_strain_rate(strain_rate_);  // follow any change of the time scale
  // steps still needed at full plate speed, plus what is left of the start-up ramp: refuse what
  // would run for ever (a strain rate or a time step many orders of magnitude off)
  const double rate = strain_rate_ * sys_.time_scale();  // simulation strain rate
  const double ramp_left = std::max(2.0 * ramp_strain_ / rate - elapsed_, 0.0);  // s of the ramp still to go
  const double need = (std::max(target - strain(), 0.0) / rate + ramp_left) / sys_.dt();
  if (target > strain() && !(need <= kMaxAdvanceSteps))
    throw std::invalid_argument("advancing to strain = " + num(target) + " at strain_rate = " + num(strain_rate_) +
                                " 1/s (time scale " + num(sys_.time_scale()) + ", dt = " + num(sys_.dt()) +
                                " s) would take about " + num(need) + " steps, more than " + num(kMaxAdvanceSteps) +
                                ": check the strain rate, the time scale and the time step");
  sys_.note_external_loads();  // nothing writes them during this loop
  for (long k = 0; k < max_steps; ++k) {
    if (strain() >= target) break;
    // the plate where this step leaves it (the step moves it by the same expression): when the
    // loop will step again, this step's gather may do the next step's drift too (drift_next)
    const Wall& top = sys_.wall(top_);
    const double z_after = (top.point + sys_.dt() * top.velocity).z();
    sys_.step_with_noted_loads(k + 1 < max_steps && (z_top0_ - z_after) / H0_ < target);
    elapsed_ += sys_.dt();
    if (ramp_strain_ > 0.0 && elapsed_ <= 2.0 * ramp_strain_ * H0_ / (strain_rate_ * H0_ * sys_.time_scale()) + sys_.dt())
      apply_velocity_();
    const double f = sys_.wall(top_).force.z();
    sum_top_ += f * sys_.dt();
    sum_bottom_ += -sys_.wall(bottom_).force.z() * sys_.dt();
    sum_time_ += sys_.dt();
    if (f > peak_force_) {
      peak_force_ = f;
      peak_strain_ = strain();
    }
  }
  if (sys_.drifted_ahead())  // a guard: the prediction above is exact, so this cannot happen silently
    throw std::logic_error("Loader: the System was left half a step ahead at strain " + num(strain()) +
                           " (target " + num(target) + "); please report this");
  return strain() >= target;
}

void Loader::take_mean_forces(double& top, double& bottom) {
  if (sum_time_ > 0.0) {
    top = sum_top_ / sum_time_;
    bottom = sum_bottom_ / sum_time_;
  } else {
    top = sys_.wall(top_).force.z();
    bottom = -sys_.wall(bottom_).force.z();
  }
  sum_top_ = sum_bottom_ = sum_time_ = 0.0;
}

double Loader::take_peak(double& strain_at_peak) {
  const double f = peak_force_;
  strain_at_peak = peak_strain_;
  peak_force_ = -1e300;
  return f;
}

std::vector<double> Loader::save_state() const {
  return {elapsed_, peak_force_, peak_strain_, sum_top_, sum_bottom_, sum_time_, ramp_strain_, strain_rate_};
}

void Loader::load_state(const std::vector<double>& s) {
  if (s.size() != 8) throw std::invalid_argument("loader state must hold 8 numbers");
  elapsed_ = s[0];
  peak_force_ = s[1];
  peak_strain_ = s[2];
  sum_top_ = s[3];
  sum_bottom_ = s[4];
  sum_time_ = s[5];
  ramp_strain_ = s[6];
  strain_rate_ = s[7];
  apply_velocity_();
}

LoaderState Loader::state() const {
  LoaderState s;
  s.strain = strain();
  s.time = sys_.time();
  s.physical_time = sys_.physical_time();
  // force of the grains on the plates, compressive positive
  s.top_force = sys_.wall(top_).force.z();
  s.bottom_force = -sys_.wall(bottom_).force.z();
  s.top_stress = s.top_force / A0_;
  s.bottom_stress = s.bottom_force / A0_;
  const double area_now = mode_ == "unconfined" ? A0_ / std::max(1.0 - s.strain, 1e-9) : A0_;
  s.top_stress_current = s.top_force / area_now;
  s.density = rho0_ / std::max(1.0 - s.strain, 1e-9);
  return s;
}

}  // namespace snowdem

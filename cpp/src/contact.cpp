// Exact restitution <-> damping-ratio map of the damped Hertz contact.
#include <cmath>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>

#include "snowdem/contact.hpp"

namespace snowdem {

namespace {
// Right-hand side of the dimensionless damped Hertz impact with no attraction:
// x'' = -max(0, x^(3/2) + sqrt(5) beta x^(1/4) x'). Scale-free, so e depends on beta only.
inline double accel(double x, double v, double beta) {
  if (x <= 0.0) return 0.0;
  const double f = std::pow(x, 1.5) + 2.2360679774997896 * beta * std::pow(x, 0.25) * v;
  return f > 0.0 ? -f : 0.0;
}
}  // namespace

double hertz_restitution_for_beta(double beta) {
  if (!(beta >= 0.0)) throw std::invalid_argument("beta must be >= 0");
  // RK4 with a small fixed step; the undamped contact lasts 2.94 time units.
  const double h = 2e-4;
  double x = 0.0, v = 1.0;
  for (int it = 0; it < 2000000; ++it) {
    const double k1x = v, k1v = accel(x, v, beta);
    const double k2x = v + 0.5 * h * k1v, k2v = accel(x + 0.5 * h * k1x, v + 0.5 * h * k1v, beta);
    const double k3x = v + 0.5 * h * k2v, k3v = accel(x + 0.5 * h * k2x, v + 0.5 * h * k2v, beta);
    const double k4x = v + h * k3v, k4v = accel(x + h * k3x, v + h * k3v, beta);
    const double xn = x + h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double vn = v + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (xn <= 0.0 && it > 0) {
      // linear interpolation of the exit velocity at x = 0
      return -(v + (vn - v) * (x / (x - xn)));
    }
    x = xn;
    v = vn;
    if (v >= 0.0 && x > 0.0 && accel(x, v, beta) == 0.0 && v < 1e-12) return 0.0;
  }
  return 0.0;  // never left the contact within the horizon: fully damped
}

namespace {
double solve_beta_for_restitution(double e) {
  double lo = 0.0, hi = 1.0;
  while (hertz_restitution_for_beta(hi) > e) hi *= 2.0;
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (hertz_restitution_for_beta(mid) > e) lo = mid; else hi = mid;
    if (hi - lo < 1e-12 * hi) break;
  }
  return 0.5 * (lo + hi);
}
}  // namespace

// Each solve integrates some 10^5-10^6 RK4 steps (0.3-0.5 s measured); a System and each of
// its walls ask for one, mostly with the same few restitutions, so the answers are kept: the
// same value each time, bit for bit, at no cost after the first.
double hertz_beta_for_restitution(double e) {
  if (!(e > 0.0 && e <= 1.0))
    throw std::invalid_argument("restitution = " + std::to_string(e) +
                                " is not allowed: the Hertz law needs 0 < restitution <= 1");
  if (e == 1.0) return 0.0;
  static std::mutex guard;
  static std::map<double, double> solved;
  {
    const std::lock_guard<std::mutex> lock(guard);
    const auto it = solved.find(e);
    if (it != solved.end()) return it->second;
  }
  const double beta = solve_beta_for_restitution(e);
  const std::lock_guard<std::mutex> lock(guard);
  solved.emplace(e, beta);
  return beta;
}

}  // namespace snowdem

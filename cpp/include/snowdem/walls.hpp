// Rigid walls: planes (the loading plates, each with a prescribed velocity) and a confining
// cylinder (grains inside it). Each wall has its own contact law parameters, keeps the
// contact history of every grain touching it, and reports the force the grains exert on it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "snowdem/contact.hpp"
#include "snowdem/vec.hpp"

namespace snowdem {

// Material of a wall as the user gives it; resolved into ContactLawParams by the System.
struct WallMaterial {
  double youngs_modulus = 0.0;  // Pa; 0 or inf = rigid
  double poisson_ratio = 0.3;
  double friction = 0.2;        // grain-wall Coulomb coefficient
  double restitution = 1.0;     // Hertz law only (the ice law uses eq. 6)
};

enum class WallKind : int { Plane = 0, Cylinder = 1 };

struct Wall {
  WallKind kind = WallKind::Plane;
  std::string name;
  Vec3 point = Vec3::Zero();     // plane: a point on it; cylinder: a point on the axis
  Vec3 normal = Vec3(0, 0, 1);   // plane: unit normal towards the grains; cylinder: axis
  double radius = 0.0;           // cylinder radius
  Vec3 velocity = Vec3::Zero();  // prescribed (simulation-time) velocity
  WallMaterial material;
  ContactLawParams law;
  // results
  Vec3 force = Vec3::Zero();     // force exerted by the grains on the wall (N), last step
  double work = 0.0;             // work done by the wall on the grains (J), accumulated
  Vec3 displacement = Vec3::Zero();  // since the last neighbour build
  // contact state
  std::vector<ContactHistory> hist;      // one per grain
  std::vector<std::uint32_t> candidates; // grains within the skin at the last build
  std::size_t slot_begin = 0;            // the candidates' first slot in the System's wall slots
};

// Signed gap and inward unit normal of a sphere (centre x, radius r) against a wall, and the
// distance from the sphere centre to the contact point.
inline void wall_geometry(const Wall& w, const Vec3& x, double r, double& overlap, Vec3& n_out,
                          double& lever) {
  if (w.kind == WallKind::Plane) {
    const double d = (x - w.point).dot(w.normal);
    overlap = r - d;
    n_out = -w.normal;  // from the grain towards the wall
    lever = d;
  } else {
    Vec3 rel = x - w.point;
    rel -= w.normal * rel.dot(w.normal);
    const double rho = rel.norm();
    overlap = rho + r - w.radius;
    n_out = rho > 0.0 ? Vec3(rel / rho) : any_perpendicular(w.normal);
    lever = w.radius - rho;
  }
}

}  // namespace snowdem

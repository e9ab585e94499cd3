// Orientation update of spherical grains (output only: no force depends on it).
#pragma once

#include <cstddef>

namespace snowdem {

// q += half_dt (0, w) q for n grains, each renormalised: quat holds n rows of (w, x, y, z),
// angvel n rows of (x, y, z). First order in |w| dt per step, without the sin/cos of the
// exact rotation; the result does not depend on how a caller splits the grains into calls.
void advance_orientations(double* quat, const double* angvel, std::size_t n, double half_dt);

}  // namespace snowdem

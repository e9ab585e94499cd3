// Orientation update (see orientation.hpp), four grains per instruction.
//
// The grains' rows are transposed in registers so that each lane holds one grain and the
// arithmetic runs across grains; every lane repeats the one-grain formula in the same order,
// so the result is the same whichever lane (or the padded last block) a grain lands in. Left
// to itself the compiler vectorised inside a grain (one 4-wide vector per quaternion): a chain
// of shuffles, 5-10 % of a step in the profiles (benchmarks/README.md).
#include "snowdem/orientation.hpp"
#include "snowdem/vector_shuffle.hpp"

#include <cmath>
#include <cstring>

namespace snowdem {

namespace {
// Where the loader supports it, an AVX2 copy is chosen at load time (GCC function
// multiversioning); "avx2" without FMA, so both copies round alike.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define SNOWDEM_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define SNOWDEM_CLONES
#endif

typedef double V4 __attribute__((vector_size(32)));
typedef double V4u __attribute__((vector_size(32), aligned(8)));  // for loads and stores of rows
typedef long long Idx4 __attribute__((vector_size(32)));

// rows r[0..3] <-> columns (an involution: the same call transposes back)
__attribute__((always_inline)) inline void transpose4(V4* r) {
  const V4 t0 = SNOWDEM_SHUFFLE(Idx4, r[0], r[1], 0, 4, 1, 5), t1 = SNOWDEM_SHUFFLE(Idx4, r[0], r[1], 2, 6, 3, 7);
  const V4 t2 = SNOWDEM_SHUFFLE(Idx4, r[2], r[3], 0, 4, 1, 5), t3 = SNOWDEM_SHUFFLE(Idx4, r[2], r[3], 2, 6, 3, 7);
  r[0] = SNOWDEM_SHUFFLE(Idx4, t0, t2, 0, 1, 4, 5);
  r[1] = SNOWDEM_SHUFFLE(Idx4, t0, t2, 2, 3, 6, 7);
  r[2] = SNOWDEM_SHUFFLE(Idx4, t1, t3, 0, 1, 4, 5);
  r[3] = SNOWDEM_SHUFFLE(Idx4, t1, t3, 2, 3, 6, 7);
}

// four consecutive grains: quat 16 doubles, angvel 12 doubles
__attribute__((always_inline)) inline void advance_block(double* quat, const double* w, double hw) {
  // whole rows straight into registers (a copy through the stack would stall each load
  // behind the narrower stores of the copy)
  V4 r[4];
  for (int l = 0; l < 4; ++l) r[l] = *reinterpret_cast<const V4u*>(quat + 4 * l);
  transpose4(r);
  const V4 q0 = r[0], q1 = r[1], q2 = r[2], q3 = r[3];
  const V4 wx = V4{w[0], w[3], w[6], w[9]} * hw;
  const V4 wy = V4{w[1], w[4], w[7], w[10]} * hw;
  const V4 wz = V4{w[2], w[5], w[8], w[11]} * hw;
  const V4 a0 = q0 - wx * q1 - wy * q2 - wz * q3;
  const V4 a1 = q1 + wx * q0 + wy * q3 - wz * q2;
  const V4 a2 = q2 - wx * q3 + wy * q0 + wz * q1;
  const V4 a3 = q3 + wx * q2 - wy * q1 + wz * q0;
  // |a|^2 = 1 + e with e ~ |w dt / 2|^2 (a unit q plus an orthogonal increment): below
  // |e| = 1e-6 the series of (1 + e)^(-1/2) to e^2 is exact to round-off (next term
  // 5/16 |e|^3 <= 3e-19), and spares the root and the division
  const V4 e = (a0 * a0 + a1 * a1 + a2 * a2 + a3 * a3) - 1.0;
  V4 inv = 1.0 - e * (0.5 - 0.375 * e);
  for (int l = 0; l < 4; ++l)
    if (!(std::fabs(e[l]) < 1e-6)) inv[l] = 1.0 / std::sqrt(1.0 + e[l]);
  r[0] = a0 * inv;
  r[1] = a1 * inv;
  r[2] = a2 * inv;
  r[3] = a3 * inv;
  transpose4(r);
  for (int l = 0; l < 4; ++l) *reinterpret_cast<V4u*>(quat + 4 * l) = r[l];
}
}  // namespace

SNOWDEM_CLONES void advance_orientations(double* quat, const double* angvel, std::size_t n, double half_dt) {
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) advance_block(quat + 4 * i, angvel + 3 * i, half_dt);
  if (i < n) {  // the last 1-3 grains, padded with resting unit quaternions
    double q[16] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0}, w[12] = {};
    const std::size_t m = n - i;
    std::memcpy(q, quat + 4 * i, 4 * m * sizeof(double));
    std::memcpy(w, angvel + 3 * i, 3 * m * sizeof(double));
    advance_block(q, w, half_dt);
    std::memcpy(quat + 4 * i, q, 4 * m * sizeof(double));
  }
}

}  // namespace snowdem

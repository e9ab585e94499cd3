// The SSE2 kernel with each block's head formed one block ahead, as the AVX-512 kernel forms it
// (bond_simd_kernel.inc, kHeadAhead). Never chosen by itself: SNOWDEM_BOND_KERNEL=sse2-ahead runs
// it, so that the tests check that path bit for bit on every x86-64 machine, AVX-512 or not.
#include <emmintrin.h>
#define SNOWDEM_SIMD_SQRT(v) ((V)_mm_sqrt_pd((__m128d)(v)))
#define SNOWDEM_SIMD_ANY(m) _mm_movemask_pd((__m128d)(m))
#define SNOWDEM_SIMD_W 2
#define SNOWDEM_SIMD_HEAD_AHEAD 1
#define SNOWDEM_SIMD_NAME bond_kernel_sse2_ahead
#include "bond_simd_kernel.inc"

// Vectorised intact-bond kernel, 2 lanes: SSE2, the x86-64 baseline (built only on x86-64, see
// CMakeLists.txt).
#include <emmintrin.h>
#define SNOWDEM_SIMD_SQRT(v) ((V)_mm_sqrt_pd((__m128d)(v)))
#define SNOWDEM_SIMD_ANY(m) _mm_movemask_pd((__m128d)(m))
#define SNOWDEM_SIMD_W 2
#define SNOWDEM_SIMD_NAME bond_kernel_sse2
#include "bond_simd_kernel.inc"

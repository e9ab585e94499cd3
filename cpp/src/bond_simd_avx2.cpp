// Vectorised intact-bond kernel, 4 lanes, compiled with -mavx2 -mfma -ffp-contract=off (see
// CMakeLists.txt); called only when the CPU reports AVX2 and FMA.
#include <immintrin.h>
#define SNOWDEM_SIMD_SQRT(v) ((V)_mm256_sqrt_pd((__m256d)(v)))
#define SNOWDEM_SIMD_ANY(m) _mm256_movemask_pd((__m256d)(m))
#define SNOWDEM_SIMD_W 4
#define SNOWDEM_SIMD_NAME bond_kernel_avx2
#include "bond_simd_kernel.inc"

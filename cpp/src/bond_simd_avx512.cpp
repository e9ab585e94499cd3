// Vectorised intact-bond kernel, 8 lanes, compiled with -mavx512f -mavx512dq -mavx512vl
// -ffp-contract=off (see CMakeLists.txt); called only when the CPU reports those.
#include <immintrin.h>
// (the masked form with every lane set: _mm512_sqrt_pd trips a false GCC 12 warning)
#define SNOWDEM_SIMD_SQRT(v) ((V)_mm512_mask_sqrt_pd((__m512d)(v), (__mmask8)0xFF, (__m512d)(v)))
#define SNOWDEM_SIMD_ANY(m) _mm512_movepi64_mask((__m512i)(m))  // AVX512DQ
#define SNOWDEM_SIMD_W 8
#define SNOWDEM_SIMD_NAME bond_kernel_avx512
#include "bond_simd_kernel.inc"

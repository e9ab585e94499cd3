// One spelling of a constant two-input lane shuffle for GCC's vector extensions, on every
// compiler that builds snowdem: __builtin_shufflevector (clang; GCC from 12) takes the lane
// indices as constants, older GCC has only __builtin_shuffle with a mask vector (GCC 11 is the
// compiler of Ubuntu 22.04 and RHEL 9). Both lower to the same permutation; they only move bits,
// so the kernels' results do not depend on which one a compiler takes.
#pragma once

#if defined(__clang__) || (defined(__GNUC__) && __GNUC__ >= 12)
#define SNOWDEM_HAS_SHUFFLEVECTOR 1
// SNOWDEM_SHUFFLE(MaskType, a, b, i0, i1, ...): lane k of the result is lane i_k of a:b
#define SNOWDEM_SHUFFLE(MaskType, a, b, ...) __builtin_shufflevector(a, b, __VA_ARGS__)
#else
#define SNOWDEM_HAS_SHUFFLEVECTOR 0
#define SNOWDEM_SHUFFLE(MaskType, a, b, ...) __builtin_shuffle(a, b, MaskType{__VA_ARGS__})
#endif

// Thin OpenMP helpers, so the code also builds (serially) without OpenMP.
#pragma once

#include <cstddef>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace snowdem {

inline int thread_id() {
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}

inline int num_threads() {
#ifdef _OPENMP
  return omp_get_num_threads();
#else
  return 1;
#endif
}

inline int max_threads() {
#ifdef _OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}

// Runs body() as one OpenMP parallel region of `threads` threads, or straight on the calling
// thread when that is 1: libgomp starts and ends even a team of one, at 0.6 us and a futex
// syscall a region on the AMD EPYC host (benchmarks/README.md, session 26) -- a tenth of the
// demo's one-thread step. Orphaned `omp for` and `omp barrier` inside body bind to the team, or
// without one run on the calling thread alone.
template <class Body>
inline void parallel_region(int threads, Body&& body) {
#ifdef _OPENMP
  if (threads > 1) {
#pragma omp parallel num_threads(threads)
    body();
    return;
  }
#endif
  body();
}

// Grains a thread needs before another thread pays: a step of a small sample is a few tens of
// microseconds, and the threads' joins inside it cost more than the second thread gives. Measured
// on the 2-vCPU AMD EPYC host (two threads / one thread, the bonded and unbonded peer scenes,
// benchmarks/results/scaling_2026-12-21_epyc.json): x1.02 / x0.98 at 1,000 grains, x1.36 / x1.21 at
// 2,000, x1.65 / x1.65 at 5,000; the demo's 147-grain sample x0.84 (0.72-0.89, 2026-12-22, in one
// process, alternating): slower on two.
constexpr int kGrainsPerThread = 1000;

// The threads of a System built with threads = 0: one per kGrainsPerThread grains, at least one,
// at most the OpenMP maximum (OMP_NUM_THREADS, else the cores).
inline int auto_threads(std::size_t n_grains) {
  const std::size_t wanted = n_grains / static_cast<std::size_t>(kGrainsPerThread);
  const int most = max_threads();
  return wanted < 1 ? 1 : wanted >= static_cast<std::size_t>(most) ? most : static_cast<int>(wanted);
}

}  // namespace snowdem

// A parallel loop over [0, n) on OpenMP threads, for the remesher. Internal to nmc_remesh.
#pragma once

#include <algorithm>
#include <cstddef>
#include <exception>

namespace nmc::detail {

// Runs body(i) for i in [0, n) on up to `threads` OpenMP threads, one more
// thread per `grain` items (cheap bodies: the default; costly ones, such as a
// linear solve each: 1); rethrows an exception thrown by a body. Callers let
// every body write only its own slot, so results depend neither on the thread
// count nor on which thread ran which item. The schedule is dynamic (chunks of
// a quarter grain): costly bodies vary a lot (a patch solve, a region), and a
// static halving left one thread idle while the other worked.
template <typename F>
void parallel_for(size_t n, int threads, F body, size_t grain = 256) {
  grain = std::max<size_t>(grain, 1);
  threads = std::max(1, std::min<int>(threads, static_cast<int>(n / grain) + 1));
  const int chunk = static_cast<int>(std::max<size_t>(1, grain / 4));
  std::exception_ptr error;
  const long count = static_cast<long>(n);
#pragma omp parallel for schedule(dynamic, chunk) num_threads(threads) if (threads > 1)
  for (long i = 0; i < count; ++i) {
    try {
      body(static_cast<size_t>(i));
    } catch (...) {
#pragma omp critical(nmc_remesh_parallel_for_error)
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace nmc::detail

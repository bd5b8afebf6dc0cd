#pragma once
// Worker threads of an operation's task arena.
#include <algorithm>

#include <tbb/info.h>
#include <tbb/task_arena.h>

namespace geom::detail {

/// The arena size for a `threads` setting (0: all cores): at most the
/// machine's cores (TBB would run no more, and warns on stderr when asked
/// to; the results never depend on the count).
inline int arena_threads(int threads) {
  if (threads <= 0) return tbb::task_arena::automatic;
  return std::min(threads, std::max(1, tbb::info::default_concurrency()));
}

}  // namespace geom::detail

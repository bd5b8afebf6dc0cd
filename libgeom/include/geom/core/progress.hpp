#pragma once
/// @file
/// Progress reporting and cancellation for long operations.

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

namespace geom {

/// Shared cancellation flag. Copies share the flag, so a caller keeps one copy
/// and hands another to the operation; cancel() from any thread stops it at
/// its next check with Error(Cancelled). A default-constructed token works.
class CancelToken {
 public:
  CancelToken() : flag_(std::make_shared<std::atomic<bool>>(false)) {}
  void cancel() const noexcept { flag_->store(true, std::memory_order_relaxed); }
  void reset() const noexcept { flag_->store(false, std::memory_order_relaxed); }
  [[nodiscard]] bool cancelled() const noexcept {
    return flag_->load(std::memory_order_relaxed);
  }
  /// @throws Error(Cancelled) naming `what` when cancelled.
  void throw_if_cancelled(std::string_view what) const;

 private:
  std::shared_ptr<std::atomic<bool>> flag_;
};

/// One progress report: the phase of the operation ("octree", "marching
/// cubes", ...), the fraction of that phase done in [0, 1], the overall
/// fraction in [0, 1] and seconds since the operation started.
struct ProgressInfo {
  std::string_view phase;
  double phase_fraction = 0.0;
  double fraction = 0.0;
  double elapsed = 0.0;
};

/// Progress callback. Returning false asks the operation to stop, exactly as
/// CancelToken::cancel() does. Called from the thread that started the
/// operation only, at most every `interval` seconds plus at phase changes.
using ProgressFn = std::function<bool(const ProgressInfo&)>;

/// Helper for implementing long operations: throttles callbacks, merges the
/// callback's answer with a CancelToken, and maps phase fractions to overall
/// fractions given each phase's share of the work.
class ProgressReporter {
 public:
  ProgressReporter(ProgressFn fn, CancelToken token, double interval = 0.1);

  /// Start a phase covering [begin, end] of the overall fraction.
  void phase(std::string_view name, double begin, double end);
  /// Report progress within the current phase; may call the callback.
  /// @throws Error(Cancelled) if cancelled (by token or by the callback).
  void update(double phase_fraction);
  /// Check cancellation only (cheap; callable from worker threads).
  [[nodiscard]] bool cancelled() const noexcept { return token_.cancelled(); }
  /// @throws Error(Cancelled) if cancelled.
  void check() const;
  /// Final report (fraction 1) of the whole operation.
  void finish();
  [[nodiscard]] double elapsed() const noexcept;
  [[nodiscard]] const CancelToken& token() const noexcept { return token_; }

 private:
  void call(double phase_fraction, bool force);
  ProgressFn fn_;
  CancelToken token_;
  double interval_;
  std::string phase_;
  double begin_ = 0.0, end_ = 1.0;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace geom

#include <geom/core/progress.hpp>

#include <algorithm>
#include <string>
#include <utility>

#include <geom/core/error.hpp>

namespace geom {

void CancelToken::throw_if_cancelled(std::string_view what) const {
  if (cancelled())
    throw Error(ErrorCode::Cancelled, std::string(what) + ": cancelled");
}

ProgressReporter::ProgressReporter(ProgressFn fn, CancelToken token, double interval)
    : fn_(std::move(fn)), token_(std::move(token)), interval_(interval),
      start_(std::chrono::steady_clock::now()), last_(start_) {}

double ProgressReporter::elapsed() const noexcept {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void ProgressReporter::phase(std::string_view name, double begin, double end) {
  phase_ = std::string(name);
  begin_ = begin;
  end_ = end;
  call(0.0, true);
}

void ProgressReporter::update(double phase_fraction) { call(phase_fraction, false); }

void ProgressReporter::check() const { token_.throw_if_cancelled(phase_.empty() ? "operation" : phase_); }

void ProgressReporter::finish() {
  begin_ = end_ = 1.0;
  call(1.0, true);
}

void ProgressReporter::call(double phase_fraction, bool force) {
  check();
  if (!fn_) return;
  const auto now = std::chrono::steady_clock::now();
  if (!force && std::chrono::duration<double>(now - last_).count() < interval_) return;
  last_ = now;
  const double f = std::clamp(phase_fraction, 0.0, 1.0);
  const ProgressInfo info{phase_, f, begin_ + (end_ - begin_) * f,
                          std::chrono::duration<double>(now - start_).count()};
  if (!fn_(info)) token_.cancel();
  check();
}

}  // namespace geom

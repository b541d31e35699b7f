#include "exc/core/filters.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace exc::core {

SlopeWindow::SlopeWindow(int window, std::int64_t max_span_ns) noexcept
    : window_(std::clamp(window, 2, kCapacity)), max_span_ns_(max_span_ns) {}

void SlopeWindow::push(double value, std::int64_t time_ns) noexcept {
  values_[static_cast<std::size_t>(head_)] = value;
  times_[static_cast<std::size_t>(head_)] = time_ns;
  head_ = (head_ + 1) % kCapacity;
  count_ = std::min(count_ + 1, window_);
}

bool SlopeWindow::fit(double& value, double& slope_per_s) const noexcept {
  if (count_ < 2) return false;
  const int newest = (head_ + kCapacity - 1) % kCapacity;
  const std::int64_t t0 = times_[static_cast<std::size_t>(newest)];
  // Times relative to the newest sample keep the normal equations well conditioned.
  double n = 0, st = 0, sv = 0, stt = 0, stv = 0;
  for (int k = 0; k < count_; ++k) {
    const auto i = static_cast<std::size_t>((newest - k + kCapacity) % kCapacity);
    const std::int64_t age = t0 - times_[i];
    if (age > max_span_ns_ || age < 0) break;
    const double t = -static_cast<double>(age) * 1e-9;
    n += 1;
    st += t;
    sv += values_[i];
    stt += t * t;
    stv += t * values_[i];
  }
  const double den = n * stt - st * st;
  if (n < 2 || !(den > 1e-18)) return false;
  slope_per_s = (n * stv - st * sv) / den;
  value = (sv - slope_per_s * st) / n;  // the fitted line at the newest sample (t = 0)
  return true;
}

LowPass::LowPass(double cutoff_hz) noexcept : tau_s_(1.0 / (2.0 * std::numbers::pi * cutoff_hz)) {}

double LowPass::update(double x, double dt_s) noexcept {
  if (!primed_) {
    reset(x);
    return y_;
  }
  y_ += (1.0 - std::exp(-std::max(dt_s, 0.0) / tau_s_)) * (x - y_);
  return y_;
}

}  // namespace exc::core

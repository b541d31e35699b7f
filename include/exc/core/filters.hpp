// Small fixed-size filters for the 100 Hz loop. No allocation, no exceptions.
#pragma once

#include <array>
#include <cstdint>

namespace exc::core {

/// Least-squares line through the last N samples (value, time): the value and slope at the
/// newest sample. A window of N samples at period T lags the true slope by about (N - 1) T / 2
/// and divides white noise on the slope by sqrt(N (N^2 - 1) / 12) relative to a two-point
/// difference over one period (a first-order Savitzky-Golay differentiator).
class SlopeWindow {
 public:
  static constexpr int kCapacity = 32;

  /// window: samples used, clamped to [2, kCapacity]; max_span_ns: older samples are ignored.
  SlopeWindow() noexcept : SlopeWindow(6) {}
  explicit SlopeWindow(int window, std::int64_t max_span_ns = 100'000'000) noexcept;

  void reset() noexcept { count_ = 0; }
  void push(double value, std::int64_t time_ns) noexcept;
  /// Number of samples that the next fit may use.
  [[nodiscard]] int size() const noexcept { return count_; }
  /// Fit over the samples no older than max_span before the newest one. Returns false when fewer
  /// than two remain; value/slope are then untouched. slope is per second.
  [[nodiscard]] bool fit(double& value, double& slope_per_s) const noexcept;

 private:
  std::array<double, kCapacity> values_{};
  std::array<std::int64_t, kCapacity> times_{};
  int window_;
  std::int64_t max_span_ns_;
  int head_ = 0;  // next write position
  int count_ = 0;
};

/// First-order low-pass y += (1 - exp(-dt / tau)) (x - y), with a time-varying step.
class LowPass {
 public:
  explicit LowPass(double cutoff_hz = 5.0) noexcept;
  void reset(double value) noexcept {
    y_ = value;
    primed_ = true;
  }
  double update(double x, double dt_s) noexcept;
  [[nodiscard]] double value() const noexcept { return y_; }

 private:
  double tau_s_;
  double y_ = 0.0;
  bool primed_ = false;
};

}  // namespace exc::core

// The loop's own real-time measurements: a fixed-bucket latency histogram (percentiles without
// storing samples) and the set of them the loop keeps per cycle (ControlLoop::realtime()):
//   lateness            a cycle's start minus the deadline it was due at (Pacer)
//   compute             CLOCK_MONOTONIC from a cycle's start to its end
//   arrival_to_command  from the arrival of the newest sensor frame a command used (its receive
//                       stamp) to that command's send: the software's own share of the delay
//   sensor_to_command   from the newest sensor sample's measurement (receive stamp minus the
//                       latency the sensor reports: its filter and the CAN delay) to the send
// In lock-step the last two are in simulated time plus the measured compute, as the loop's clock.
// Real-time safe: add() and the queries neither allocate, lock nor throw. Not thread-safe: the
// loop writes, and reads it only from its own thread (the summary reads it after the loop ends).
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>

namespace exc::daemon {

/// Durations [ns] in fixed buckets: 10 us wide up to 2 ms, 0.5 ms wide up to 100 ms, then one
/// bucket for everything beyond. A percentile is the upper edge of the bucket it falls in (an upper
/// bound, at most one bucket above the true value), capped by the exact maximum.
class LatencyHistogram {
 public:
  static constexpr std::int64_t kFineNs = 10'000, kFineEndNs = 2'000'000;
  static constexpr std::int64_t kCoarseNs = 500'000, kCoarseEndNs = 100'000'000;
  static constexpr std::size_t kFine = kFineEndNs / kFineNs;
  static constexpr std::size_t kCoarse = (kCoarseEndNs - kFineEndNs) / kCoarseNs;
  static constexpr std::size_t kBuckets = kFine + kCoarse + 1;

  void add(std::int64_t ns) noexcept {
    const std::int64_t v = std::max<std::int64_t>(ns, 0);
    ++counts_[bucket(v)];
    ++count_;
    max_ns_ = count_ == 1 ? v : std::max(max_ns_, v);
  }
  [[nodiscard]] std::int64_t count() const noexcept { return count_; }
  [[nodiscard]] std::int64_t max_ns() const noexcept { return max_ns_; }
  /// The q-quantile (0..1) [ns]; 0 with no samples.
  [[nodiscard]] std::int64_t percentile_ns(double q) const noexcept {
    if (count_ == 0) return 0;
    const double qq = std::clamp(q, 0.0, 1.0);
    // The smallest bucket holding at least ceil(q * n) samples.
    auto need = static_cast<std::int64_t>(qq * static_cast<double>(count_) + 0.999999);
    need = std::clamp<std::int64_t>(need, 1, count_);
    std::int64_t seen = 0;
    for (std::size_t i = 0; i < kBuckets; ++i) {
      seen += counts_[i];
      if (seen >= need) return std::min(upper_edge(i), max_ns_);
    }
    return max_ns_;
  }

 private:
  static std::size_t bucket(std::int64_t v) noexcept {
    if (v < kFineEndNs) return static_cast<std::size_t>(v / kFineNs);
    if (v < kCoarseEndNs) return kFine + static_cast<std::size_t>((v - kFineEndNs) / kCoarseNs);
    return kBuckets - 1;
  }
  static std::int64_t upper_edge(std::size_t i) noexcept {
    if (i < kFine) return static_cast<std::int64_t>(i + 1) * kFineNs;
    if (i < kFine + kCoarse) return kFineEndNs + static_cast<std::int64_t>(i - kFine + 1) * kCoarseNs;
    return INT64_MAX;
  }

  std::array<std::int64_t, kBuckets> counts_{};
  std::int64_t count_ = 0;
  std::int64_t max_ns_ = 0;
};

/// Upper edges of the coarse lateness classes published on EXC_STATE (arm_state_t
/// lateness_histogram): < 0.5 ms, < 1 ms, < 2 ms, < 5 ms, < 10 ms, and the rest.
inline constexpr std::array<std::int64_t, 5> kLatenessClassEdgesNs{500'000, 1'000'000, 2'000'000, 5'000'000,
                                                                   10'000'000};

struct RealtimeStats {
  LatencyHistogram lateness;
  LatencyHistogram compute;
  LatencyHistogram arrival_to_command;
  LatencyHistogram sensor_to_command;         ///< the newest sample's age at the send
  LatencyHistogram sensor_to_command_oldest;  ///< the oldest of the four sensors' at the send
  std::array<std::int64_t, kLatenessClassEdgesNs.size() + 1> lateness_classes{};
  std::int64_t late_cycles = 0;  ///< the pacer's count (a start later than a fifth of a period)

  void add_lateness(std::int64_t ns) noexcept {
    lateness.add(ns);
    std::size_t k = 0;
    while (k < kLatenessClassEdgesNs.size() && ns >= kLatenessClassEdgesNs[k]) ++k;
    ++lateness_classes[k];
  }
};

}  // namespace exc::daemon

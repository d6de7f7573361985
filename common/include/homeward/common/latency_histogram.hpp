#pragma once
// A fixed-size latency histogram for the real-time threads (the control loop, the drivers' I/O):
// 1 us bins up to 20 ms, one overflow bin, and the exact maximum. Recording is a bounds check
// and an increment: no allocation, no lock.

#include <algorithm>
#include <array>
#include <cstdint>

namespace homeward {

class LatencyHistogram {
 public:
  static constexpr int64_t kBinNs = 1000;
  static constexpr std::size_t kBins = 20000;

  void record(int64_t ns) noexcept {
    if (ns < 0) {
      ns = 0;
    }
    const auto bin = static_cast<std::size_t>(ns / kBinNs);
    ++bins_[std::min(bin, kBins)];
    ++count_;
    max_ns_ = std::max(max_ns_, ns);
  }

  /// The q-quantile (0..1) in microseconds, at bin resolution (the overflow bin reports max).
  double percentile_us(double q) const noexcept {
    if (count_ == 0) {
      return 0.0;
    }
    const auto rank = static_cast<uint64_t>(q * static_cast<double>(count_ - 1)) + 1;
    uint64_t seen = 0;
    for (std::size_t i = 0; i <= kBins; ++i) {
      seen += bins_[i];
      if (seen >= rank) {
        return i == kBins ? static_cast<double>(max_ns_) / 1e3
                          : static_cast<double>(i * kBinNs + kBinNs / 2) / 1e3;
      }
    }
    return static_cast<double>(max_ns_) / 1e3;
  }
  double max_us() const noexcept { return static_cast<double>(max_ns_) / 1e3; }
  uint64_t count() const noexcept { return count_; }
  uint64_t above_us(double us) const noexcept {
    uint64_t n = 0;
    for (std::size_t i = static_cast<std::size_t>(us * 1e3 / kBinNs); i <= kBins; ++i) {
      n += bins_[i];
    }
    return n;
  }
  void clear() noexcept {
    bins_.fill(0);
    count_ = 0;
    max_ns_ = 0;
  }

 private:
  std::array<uint64_t, kBins + 1> bins_{};
  uint64_t count_ = 0;
  int64_t max_ns_ = 0;
};

}  // namespace homeward

#pragma once
// What perception puts in its flight log (flightlog/flight_recorder.hpp): one record per frame
// (perception_frame) with the snapshot's outcome and the time each stage of the frame took,
// and each phase change as a logged line. Packing only, from the frame thread.

#include <cstdint>
#include <vector>

#include "homeward/flightlog/flight_recorder.hpp"
#include "homeward/ipc/localization_snapshot.hpp"
#include "homeward/perception/perception_core.hpp"

namespace homeward::perception {

class PerceptionLog {
 public:
  enum TopicId : uint16_t { kFrame = 0 };
  static std::vector<flightlog::Topic> topics();

  explicit PerceptionLog(flightlog::FlightRecorder& recorder) : recorder_(recorder) {}
  void on_frame(const FrameReport& r, const ipc::LocalizationSnapshot& s, int64_t now_ns) noexcept;

 private:
  flightlog::FlightRecorder& recorder_;
  ipc::Phase phase_ = ipc::Phase::kIdle;
};

}  // namespace homeward::perception

#include "homeward/perception/perception_log.hpp"

#include <cstdio>

#include "homeward/flightlog/ulog_writer.hpp"

namespace homeward::perception {
namespace {

uint64_t us(int64_t ns) { return ns > 0 ? static_cast<uint64_t>(ns / 1000) : 0; }
float f(double v) { return static_cast<float>(v); }

const char* phase_name(ipc::Phase p) {
  switch (p) {
    case ipc::Phase::kIdle:
      return "IDLE";
    case ipc::Phase::kLearn:
      return "LEARN";
    case ipc::Phase::kReturn:
      return "RETURN";
  }
  return "?";
}

}  // namespace

std::vector<flightlog::Topic> PerceptionLog::topics() {
  return {{"perception_frame",
           "uint64_t timestamp;uint64_t image_timestamp;uint64_t sequence;uint8_t phase;"
           "uint8_t vo_ok;uint8_t keyframe;uint8_t duplicate;uint8_t localization_try;"
           "uint8_t localized;uint32_t vo_inliers;uint32_t localization_inliers;"
           "float extraction_ms;float stereo_ms;float matching_ms;float estimation_ms;"
           "float keyframe_ms;float localization_ms;float store_ms;float frame_ms;"
           "float image_to_publish_ms;float distance_to_start_m;"}};
}

void PerceptionLog::on_frame(const FrameReport& r, const ipc::LocalizationSnapshot& s,
                             int64_t now_ns) noexcept {
  uint8_t buf[flightlog::FlightRecorder::kMaxPayload];
  flightlog::UlogPacker p(buf, sizeof(buf));
  p.put(us(now_ns))
      .put(us(s.image_t_ns))
      .put(s.sequence)
      .put(static_cast<uint8_t>(s.phase))
      .put(static_cast<uint8_t>(r.vo.ok))
      .put(static_cast<uint8_t>(r.vo.new_keyframe))
      .put(static_cast<uint8_t>(r.duplicate))
      .put(static_cast<uint8_t>(r.keyframe_localization))
      .put(static_cast<uint8_t>(r.localized))
      .put(static_cast<uint32_t>(r.vo.inliers))
      .put(static_cast<uint32_t>(r.localization_inliers))
      .put(f(r.vo.timing.extraction_ms()))
      .put(f(r.vo.timing.stereo_ms))
      .put(f(r.vo.timing.matching_ms))
      .put(f(r.vo.timing.estimation_ms()))
      .put(f(r.vo.timing.keyframe_ms))
      .put(f(r.localization_ms))
      .put(f(r.store_ms))
      .put(f(r.frame_ms))
      .put(f(static_cast<double>(now_ns - s.image_t_ns) / 1e6))
      .put(f(s.distance_to_start_m));
  recorder_.record(kFrame, buf, p.size());
  if (s.phase != phase_) {
    char line[flightlog::FlightRecorder::kMaxText];
    std::snprintf(line, sizeof(line), "perception: %s -> %s", phase_name(phase_),
                  phase_name(s.phase));
    recorder_.text('6', us(now_ns), line);
    phase_ = s.phase;
  }
}

}  // namespace homeward::perception

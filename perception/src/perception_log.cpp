#include "homeward/perception/perception_log.hpp"

#include <cstdio>

#include "homeward/flightlog/ulog_writer.hpp"

namespace homeward::perception {
namespace {

using flightlog::as_float;
using flightlog::to_us;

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
  p.put(to_us(now_ns))
      .put(to_us(s.image_t_ns))
      .put(s.sequence)
      .put(static_cast<uint8_t>(s.phase))
      .put(static_cast<uint8_t>(r.vo.ok))
      .put(static_cast<uint8_t>(r.vo.new_keyframe))
      .put(static_cast<uint8_t>(r.duplicate))
      .put(static_cast<uint8_t>(r.keyframe_localization))
      .put(static_cast<uint8_t>(r.localized))
      .put(static_cast<uint32_t>(r.vo.inliers))
      .put(static_cast<uint32_t>(r.localization_inliers))
      .put(as_float(r.vo.timing.extraction_ms()))
      .put(as_float(r.vo.timing.stereo_ms))
      .put(as_float(r.vo.timing.matching_ms))
      .put(as_float(r.vo.timing.estimation_ms()))
      .put(as_float(r.vo.timing.keyframe_ms))
      .put(as_float(r.localization_ms))
      .put(as_float(r.store_ms))
      .put(as_float(r.frame_ms))
      .put(as_float(static_cast<double>(now_ns - s.image_t_ns) / 1e6))
      .put(as_float(s.distance_to_start_m));
  recorder_.record(kFrame, buf, p.size());
  if (s.phase != phase_) {
    char line[flightlog::FlightRecorder::kMaxText];
    std::snprintf(line, sizeof(line), "perception: %s -> %s", phase_name(phase_),
                  phase_name(s.phase));
    recorder_.text('6', to_us(now_ns), line);
    phase_ = s.phase;
  }
}

}  // namespace homeward::perception

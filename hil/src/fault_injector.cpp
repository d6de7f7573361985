#include "homeward/hil/fault_injector.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "homeward/common/clock.hpp"
#include "homeward/hil/bench.hpp"
#include "homeward/ipc/pose_msg.hpp"

namespace homeward::hil {

namespace {

const char* const kKinds[] = {
    "camera_freeze",    "autopilot_link_loss", "gimbal_silent",      "gimbal_jam",
    "snapshot_corrupt", "localization_jump",   "perception_latency", "gust"};

bool within(const FaultSpec& f, int64_t now_ns) {
  const double t = ns_to_seconds(now_ns);
  return t >= f.at_s && t < f.at_s + f.duration_s;
}

}  // namespace

FaultInjector::FaultInjector(std::vector<FaultSpec> faults) : faults_(std::move(faults)) {
  for (const auto& f : faults_) {
    bool known = false;
    for (const char* k : kKinds) {
      known = known || f.type == k;
    }
    if (!known) {
      std::string list;
      for (const char* k : kKinds) {
        list += list.empty() ? k : std::string(", ") + k;
      }
      throw std::invalid_argument("unknown fault type '" + f.type + "' (known: " + list + ")");
    }
    records_.push_back(FaultRecord{f.type, f.at_s, -1.0, "none", true});
  }
  started_.assign(faults_.size(), false);
}

bool FaultInjector::active(const std::string& type, int64_t now_ns) const {
  for (const auto& f : faults_) {
    if (f.type == type && within(f, now_ns)) {
      return true;
    }
  }
  return false;
}

void FaultInjector::apply(int64_t now_ns, Bench& bench) {
  bool silent = false, jam = false;
  Eigen::Vector3d wind = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    const auto& f = faults_[i];
    if (!within(f, now_ns)) {
      continue;
    }
    started_[i] = true;
    silent = silent || f.type == "gimbal_silent";
    jam = jam || f.type == "gimbal_jam";
    if (f.type == "gust") {
      wind += Eigen::Vector3d(0.0, -f.magnitude, 0.0);
    }
  }
  bench.gimbal_node().set_silent(silent);
  bench.gimbal().set_jammed(jam);
  bench.vehicle().set_extra_wind(wind);
}

double FaultInjector::extra_latency_ms(int64_t now_ns) const {
  double ms = 0.0;
  for (const auto& f : faults_) {
    if (f.type == "perception_latency" && within(f, now_ns)) {
      ms += f.magnitude;
    }
  }
  return ms;
}

void FaultInjector::corrupt(int64_t now_ns, ipc::LocalizationSnapshot& s) const {
  for (const auto& f : faults_) {
    if (!within(f, now_ns)) {
      continue;
    }
    if (f.type == "snapshot_corrupt") {
      s.T_leaf_trunk.x = std::numeric_limits<double>::quiet_NaN();
    } else if (f.type == "localization_jump") {
      // The leaf appears magnitude metres to the side of where it is (in the trunk frame).
      Transform T = ipc::from_msg(s.T_leaf_trunk);
      T = T * Transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(f.magnitude, 0.0, 0.0));
      s.T_leaf_trunk = ipc::to_msg(T);
    }
  }
}

void FaultInjector::on_transition(const control::Transition& t, int64_t now_ns) {
  const bool safety = t.to == control::State::kHold || t.to == control::State::kManual;
  if (!safety) {
    return;
  }
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    auto& r = records_[i];
    const double start = faults_[i].at_s;
    if (started_[i] && r.detected_after_ms < 0.0 && ns_to_seconds(now_ns) >= start) {
      r.detected_after_ms = (ns_to_seconds(t.t_ns) - start) * 1e3;
      r.action = control::to_string(t.to);
    }
  }
}

void FaultInjector::set_map_intact(bool intact) {
  for (auto& r : records_) {
    r.map_intact = intact;
  }
}

}  // namespace homeward::hil

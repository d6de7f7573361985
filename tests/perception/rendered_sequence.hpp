#pragma once
// Stereo sequences drawn by the bench's renderer at test time, with their exact ground truth:
// the camera 12 m over the village, looking along its heading and 60 degrees down (the bench's
// gimbal during learn), flown along an arc at a constant speed. Written in the KITTI odometry
// layout too, so that the shipped tools run on them as on the shared KITTI sequence.

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "homeward/common/stereo_camera.hpp"
#include "homeward/hil/stereo_renderer.hpp"
#include "homeward/hil/world.hpp"
#include "homeward/ipc/stereo_camera_msg.hpp"
#include "homeward/ipc/stereo_frame.hpp"

namespace homeward::test {

// T_world_sensor of the camera over p, in the optical frame (x right, y down, z forward).
inline Transform rendered_camera_pose(const Eigen::Vector2d& p, double heading) {
  const double pitch = 1.05;
  const Eigen::Vector3d forward(std::cos(heading) * std::cos(pitch),
                                std::sin(heading) * std::cos(pitch), -std::sin(pitch));
  const Eigen::Vector3d right(std::sin(heading), -std::cos(heading), 0.0);
  Eigen::Matrix3d C_world_sensor;
  C_world_sensor.col(0) = right;
  C_world_sensor.col(1) = forward.cross(right);
  C_world_sensor.col(2) = forward;
  return Transform(C_world_sensor, Eigen::Vector3d(p.x(), p.y(), 12.0));
}

/// Renders frames one by one along an arc (speed * dt apart, turning at turn_rate).
class RenderedSequence {
 public:
  RenderedSequence(int frames, double step_m, double turn_per_frame_rad, uint32_t seed = 21) {
    Eigen::Vector2d p(0.0, 0.0);
    double psi = 0.0;
    for (int k = 0; k < frames; ++k) {
      path_.push_back(p);
      heading_.push_back(psi);
      p += step_m * Eigen::Vector2d(std::cos(psi), std::sin(psi));
      psi += turn_per_frame_rad;
    }
    world_ = std::make_unique<hil::World>(hil::WorldConfig{}, hil::Lighting{}, seed, path_);
    renderer_ = std::make_unique<hil::StereoRenderer>(*world_, camera_, 5);
  }
  int size() const { return static_cast<int>(path_.size()); }
  const hil::CameraConfig& camera() const { return camera_; }
  StereoCamera calibration() const { return camera_.stereo_camera(); }
  Transform T_world_sensor(int k) const {
    return rendered_camera_pose(path_[static_cast<std::size_t>(k)],
                                heading_[static_cast<std::size_t>(k)]);
  }
  /// Frame k into f (in order: the exposure model runs forward in time).
  void render(int k, ipc::StereoFrame& f) {
    f.width = static_cast<uint16_t>(camera_.width);
    f.height = static_cast<uint16_t>(camera_.height);
    f.calibration = ipc::to_msg(calibration());
    f.t_ns = static_cast<int64_t>(k) * 100'000'000;
    const Transform T = T_world_sensor(k);
    renderer_->render_pair(T, T, 1.0 / camera_.rate_hz, f.left, f.right);
  }

  /// The whole sequence in the KITTI odometry layout: image_l/, image_r/ (PNG), calib.txt
  /// (P0, P1) and poses.txt (each frame in the first one's camera frame).
  void write_kitti(const std::string& dir) {
    namespace fs = std::filesystem;
    fs::create_directories(fs::path(dir) / "image_l");
    fs::create_directories(fs::path(dir) / "image_r");
    const StereoCamera c = calibration();
    std::ofstream calib(fs::path(dir) / "calib.txt");
    calib << "P0: " << c.fx << " 0 " << c.cx << " 0 0 " << c.fy << " " << c.cy << " 0 0 0 1 0\n"
          << "P1: " << c.fx << " 0 " << c.cx << " " << -c.fx * c.baseline_m << " 0 " << c.fy << " "
          << c.cy << " 0 0 0 1 0\n";
    std::ofstream poses(fs::path(dir) / "poses.txt");
    poses.precision(9);
    auto frame = std::make_unique<ipc::StereoFrame>();
    const Transform T_first_world = T_world_sensor(0).inverse();
    for (int k = 0; k < size(); ++k) {
      render(k, *frame);
      char name[32];
      std::snprintf(name, sizeof(name), "%06d.png", k);
      cv::imwrite((fs::path(dir) / "image_l" / name).string(),
                  cv::Mat(frame->height, frame->width, CV_8UC1, frame->left));
      cv::imwrite((fs::path(dir) / "image_r" / name).string(),
                  cv::Mat(frame->height, frame->width, CV_8UC1, frame->right));
      const Eigen::Matrix4d T = (T_first_world * T_world_sensor(k)).matrix();
      for (int r = 0; r < 3; ++r) {
        for (int col = 0; col < 4; ++col) {
          poses << T(r, col) << (r == 2 && col == 3 ? "\n" : " ");
        }
      }
    }
  }

 private:
  std::vector<Eigen::Vector2d> path_;
  std::vector<double> heading_;
  hil::CameraConfig camera_;
  std::unique_ptr<hil::World> world_;
  std::unique_ptr<hil::StereoRenderer> renderer_;
};

}  // namespace homeward::test

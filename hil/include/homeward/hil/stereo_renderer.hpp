#pragma once
// Renders the rectified stereo pair a ZED-like camera would see in the village: a ray per pixel
// against the ground plane (analytic) and the containers' faces (rasterised over their projected
// bounds, depth-tested), trilinear texture filtering with the footprint from the ray's exact
// derivatives, then the sensor: exposure, shot and read noise, 8-bit quantisation, and optional
// motion blur over the exposure time.

#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "homeward/common/config.hpp"
#include "homeward/common/se3.hpp"
#include "homeward/common/stereo_camera.hpp"
#include "homeward/hil/world.hpp"

namespace homeward::hil {

struct CameraConfig {
  int width = 672;
  int height = 376;
  double fx = 350.0;
  double fy = 350.0;
  double cx = -1.0;  // < 0: the image centre
  double cy = -1.0;
  double baseline_m = 0.12;
  double rate_hz = 15.0;
  double read_noise_dn = 1.5;        // sensor read noise, standard deviation in grey levels
  double shot_noise_gain = 0.04;     // variance per grey level of signal (photon noise)
  double exposure_target = 115.0;    // auto-exposure's mean grey level
  double exposure_tau_s = 0.6;       // auto-exposure's time constant
  double illumination_sigma = 0.12;  // slow changes of light (clouds), relative
  double illumination_tau_s = 8.0;
  double motion_blur_s = 0.0;  // exposure time over which to blur; 0: none
  // Blur over the exposure time the auto-exposure chose instead (exposure_per_gain_s per unit
  // of gain, at most the frame period): a darker scene exposes longer and smears more.
  bool blur_from_exposure = false;
  double exposure_per_gain_s = 0.002;
  int blur_samples = 3;

  double principal_x() const { return cx < 0.0 ? 0.5 * width : cx; }
  double principal_y() const { return cy < 0.0 ? 0.5 * height : cy; }
  /// The rendered pair's model, as a rectified stereo camera reports it.
  StereoCamera stereo_camera() const {
    return StereoCamera{fx, fy, principal_x(), principal_y(), baseline_m, width, height};
  }
  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

class StereoRenderer {
 public:
  StereoRenderer(const World& world, const CameraConfig& config, uint32_t seed);

  /// Renders the noiseless radiance (grey levels before exposure) seen by a camera at
  /// T_world_sensor (optical frame: x right, y down, z forward) into out (width * height).
  void render_radiance(const Transform& T_world_sensor, float* out) const;

  /// A full pair as the sensor delivers it: the left camera at T_world_left; with motion blur,
  /// T_world_left_end is the pose at the end of the exposure. dt_s advances the exposure and
  /// illumination models.
  void render_pair(const Transform& T_world_left, const Transform& T_world_left_end, double dt_s,
                   uint8_t* left, uint8_t* right);

  /// Renders the right eye on a second thread (the lockstep bench); the benchmark measures the
  /// one-core path.
  void set_parallel(bool parallel);

  const CameraConfig& config() const { return config_; }
  double exposure_gain() const { return gain_; }
  /// The exposure time the auto-exposure's gain stands for, at most the frame period.
  double exposure_s() const;
  /// The blur the next frame gets: the exposure time, or the fixed motion_blur_s.
  double blur_s() const {
    return config_.blur_from_exposure ? exposure_s() : config_.motion_blur_s;
  }

 private:
  void expose(const float* radiance, uint8_t* out);
  void render_blurred(const Transform& T0, const Transform& T1, float* out);

  const World& world_;
  CameraConfig config_;
  std::mt19937 rng_;
  std::vector<float> normal_table_;
  std::vector<float> radiance_;
  std::vector<float> scratch_;
  mutable std::vector<float> depth_;  // the z-buffer, reused between renders
  double gain_ = 1.0;
  double illumination_ = 1.0;
  bool first_ = true;
  bool parallel_ = false;
  std::unique_ptr<StereoRenderer> right_renderer_;  // its z-buffer and scratch, for the thread
  std::vector<float> right_radiance_;
};

}  // namespace homeward::hil

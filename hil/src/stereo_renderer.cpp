#include "homeward/hil/stereo_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>

namespace homeward::hil {

void CameraConfig::read(const ConfigNode& n) {
  n.read("width", width);
  n.read("height", height);
  n.read("fx", fx);
  n.read("fy", fy);
  n.read("cx", cx);
  n.read("cy", cy);
  n.read("baseline_m", baseline_m);
  n.read("rate_hz", rate_hz);
  n.read("read_noise_dn", read_noise_dn);
  n.read("shot_noise_gain", shot_noise_gain);
  n.read("exposure_target", exposure_target);
  n.read("exposure_tau_s", exposure_tau_s);
  n.read("illumination_sigma", illumination_sigma);
  n.read("illumination_tau_s", illumination_tau_s);
  n.read("motion_blur_s", motion_blur_s);
  n.read("blur_from_exposure", blur_from_exposure);
  n.read("exposure_per_gain_s", exposure_per_gain_s);
  n.read("blur_samples", blur_samples);
}

void CameraConfig::validate(const ConfigNode& n) const {
  n.require(width >= 64 && width <= 1280, "width", "must be in [64, 1280]");
  n.require(height >= 64 && height <= 720, "height", "must be in [64, 720]");
  n.require(fx > 0.0 && fy > 0.0, "fx", "focal lengths must be > 0");
  n.require(baseline_m > 0.0, "baseline_m", "must be > 0");
  n.require(rate_hz > 0.0 && rate_hz <= 100.0, "rate_hz", "must be in (0, 100]");
  n.require(read_noise_dn >= 0.0 && shot_noise_gain >= 0.0, "read_noise_dn", "noise must be >= 0");
  n.require(exposure_target > 10.0 && exposure_target < 245.0, "exposure_target",
            "must be in (10, 245)");
  n.require(exposure_tau_s > 0.0 && illumination_tau_s > 0.0, "exposure_tau_s",
            "time constants must be > 0");
  n.require(motion_blur_s >= 0.0 && motion_blur_s < 0.05, "motion_blur_s", "must be in [0, 0.05)");
  n.require(blur_samples >= 2 && blur_samples <= 16, "blur_samples", "must be in [2, 16]");
  n.require(exposure_per_gain_s > 0.0 && exposure_per_gain_s < 0.05, "exposure_per_gain_s",
            "must be in (0, 0.05) s");
}

StereoRenderer::StereoRenderer(const World& world, const CameraConfig& config, uint32_t seed)
    : world_(world), config_(config), rng_(seed * 747796405u + 3) {
  normal_table_.resize(1 << 20);
  std::normal_distribution<float> n01(0.0f, 1.0f);
  for (auto& v : normal_table_) {
    v = n01(rng_);
  }
  radiance_.resize(static_cast<std::size_t>(config.width) * config.height);
  scratch_.resize(radiance_.size());
}

namespace {

constexpr float kSky = 210.0f;

// The camera's rays: pixel (u, v) looks from c along d00 + u Du + v Dv, whose optical z is 1,
// so the ray parameter t at a hit is the depth along the optical axis.
struct PixelRays {
  int w = 0, h = 0;
  Eigen::Vector3d c, Du, Dv, d00;
};

PixelRays pixel_rays(const Transform& T_world_sensor, const CameraConfig& config) {
  const Eigen::Matrix3d& C = T_world_sensor.C();
  PixelRays rays;
  rays.w = config.width;
  rays.h = config.height;
  rays.c = T_world_sensor.r();
  rays.Du = C.col(0) / config.fx;
  rays.Dv = C.col(1) / config.fy;
  rays.d00 = C * Eigen::Vector3d(-config.principal_x() / config.fx,
                                 -config.principal_y() / config.fy, 1.0);
  return rays;
}

// The ground plane z = 0. For a plane n.p = k, the hit's derivative along the image is
// dp/du = t (Du - d (n.Du) / (n.d)) (differentiating p = c + t d with t = (k - n.c) / (n.d));
// its length in texels picks the texture's level of detail.
void render_ground(const PixelRays& rays, const World& world, float* out, float* depth) {
  const Texture& ground = world.ground();
  const double inv_texel = 1.0 / world.config().texel_m;
  const Eigen::Vector2d g0 = world.ground_origin();
  const Eigen::Vector3d& c = rays.c;
  const Eigen::Vector3d& Du = rays.Du;
  const Eigen::Vector3d& Dv = rays.Dv;
  for (int v = 0; v < rays.h; ++v) {
    Eigen::Vector3d d = rays.d00 + v * Dv;
    float* row = out + static_cast<std::size_t>(v) * rays.w;
    float* zrow = depth + static_cast<std::size_t>(v) * rays.w;
    for (int u = 0; u < rays.w; ++u, d += Du) {
      if (d.z() > -1e-6 || c.z() <= 0.0) {
        row[u] = kSky;
        zrow[u] = std::numeric_limits<float>::infinity();
        continue;
      }
      const double t = -c.z() / d.z();
      const double px = c.x() + t * d.x();
      const double py = c.y() + t * d.y();
      const double a = Du.z() / d.z();
      const double b = Dv.z() / d.z();
      const double pux = t * (Du.x() - d.x() * a), puy = t * (Du.y() - d.y() * a);
      const double pvx = t * (Dv.x() - d.x() * b), pvy = t * (Dv.y() - d.y() * b);
      const double fp = std::sqrt(std::max(pux * pux + puy * puy, pvx * pvx + pvy * pvy));
      row[u] = ground.sample(static_cast<float>((px - g0.x()) * inv_texel),
                             static_cast<float>((py - g0.y()) * inv_texel),
                             static_cast<float>(0.75 * fp * inv_texel));
      zrow[u] = static_cast<float>(t);
    }
  }
}

struct ImageBox {
  int u0 = 0, u1 = -1, v0 = 0, v1 = -1;
};

// The face's rectangle clipped against the near plane, its projection bounded in the image;
// false when none of it is in front of the camera or inside the image.
bool face_box(const Face& f, const Transform& T_sensor_world, const CameraConfig& config,
              ImageBox& box) {
  constexpr double kNear = 0.2;
  const Eigen::Vector3d q[4] = {T_sensor_world * f.origin, T_sensor_world * (f.origin + f.e1),
                                T_sensor_world * (f.origin + f.e1 + f.e2),
                                T_sensor_world * (f.origin + f.e2)};
  const double cx = config.principal_x();
  const double cy = config.principal_y();
  double umin = 1e18, umax = -1e18, vmin = 1e18, vmax = -1e18;
  int kept = 0;
  auto add = [&](const Eigen::Vector3d& p) {
    const double uu = config.fx * p.x() / p.z() + cx;
    const double vv = config.fy * p.y() / p.z() + cy;
    umin = std::min(umin, uu);
    umax = std::max(umax, uu);
    vmin = std::min(vmin, vv);
    vmax = std::max(vmax, vv);
    ++kept;
  };
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d& p0 = q[i];
    const Eigen::Vector3d& p1 = q[(i + 1) % 4];
    if (p0.z() >= kNear) {
      add(p0);
    }
    if ((p0.z() >= kNear) != (p1.z() >= kNear)) {
      const double s = (kNear - p0.z()) / (p1.z() - p0.z());
      add(p0 + s * (p1 - p0));
    }
  }
  if (kept == 0) {
    return false;
  }
  box.u0 = std::max(0, static_cast<int>(std::floor(umin)));
  box.u1 = std::min(config.width - 1, static_cast<int>(std::ceil(umax)));
  box.v0 = std::max(0, static_cast<int>(std::floor(vmin)));
  box.v1 = std::min(config.height - 1, static_cast<int>(std::ceil(vmax)));
  return box.u0 <= box.u1 && box.v0 <= box.v1;
}

// A container face over the pixels of its box, where it is nearer than what the z-buffer
// holds; the wall texture's level of detail from the hit's derivative, as on the ground.
void render_face(const PixelRays& rays, const Face& f, const ImageBox& box, const World& world,
                 float* out, float* depth) {
  const Texture& walls = world.walls();
  const double inv_wall = 1.0 / world.config().wall_texel_m;
  const Eigen::Vector3d& c = rays.c;
  const Eigen::Vector3d& n = f.normal;
  const double k = n.dot(f.origin - c);
  const double len1 = f.e1.norm(), len2 = f.e2.norm();
  const Eigen::Vector3d a1 = f.e1 / len1, a2 = f.e2 / len2;
  const double nDu = n.dot(rays.Du), nDv = n.dot(rays.Dv);
  for (int v = box.v0; v <= box.v1; ++v) {
    float* row = out + static_cast<std::size_t>(v) * rays.w;
    float* zrow = depth + static_cast<std::size_t>(v) * rays.w;
    Eigen::Vector3d d = rays.d00 + v * rays.Dv + box.u0 * rays.Du;
    for (int u = box.u0; u <= box.u1; ++u, d += rays.Du) {
      const double nd = n.dot(d);
      if (nd >= -1e-9) {
        continue;
      }
      const double t = k / nd;
      if (t <= 0.0 || t >= zrow[u]) {
        continue;
      }
      const Eigen::Vector3d rel = c + t * d - f.origin;
      const double s = rel.dot(a1), hh = rel.dot(a2);
      if (s < 0.0 || s > len1 || hh < 0.0 || hh > len2) {
        continue;
      }
      const Eigen::Vector3d pu = t * (rays.Du - d * (nDu / nd));
      const Eigen::Vector3d pv = t * (rays.Dv - d * (nDv / nd));
      const double fp = std::sqrt(std::max(pu.squaredNorm(), pv.squaredNorm())) * inv_wall;
      const float lod = fp > 1.0 ? static_cast<float>(std::log2(fp * 0.75)) : 0.0f;
      const int l0 = std::clamp(static_cast<int>(lod), 0, walls.levels() - 1);
      const float scale = 1.0f / static_cast<float>(1 << l0);
      const float value = walls.sample_level_wrapped(
          l0, (f.atlas_offset.x() + static_cast<float>(s * inv_wall)) * scale,
          (f.atlas_offset.y() + static_cast<float>(hh * inv_wall)) * scale);
      row[u] = f.brightness * value;
      zrow[u] = static_cast<float>(t);
    }
  }
}

}  // namespace

// The ground first, then the container faces, nearest wins (a z-buffer).
void StereoRenderer::render_radiance(const Transform& T_world_sensor, float* out) const {
  const PixelRays rays = pixel_rays(T_world_sensor, config_);
  depth_.resize(static_cast<std::size_t>(rays.w) * rays.h);
  render_ground(rays, world_, out, depth_.data());
  const Transform T_sensor_world = T_world_sensor.inverse();
  for (const Face& f : world_.faces()) {
    if (f.normal.dot(rays.c - f.origin) <= 0.0) {
      continue;  // seen from behind
    }
    ImageBox box;
    if (face_box(f, T_sensor_world, config_, box)) {
      render_face(rays, f, box, world_, out, depth_.data());
    }
  }
}

void StereoRenderer::set_parallel(bool parallel) {
  parallel_ = parallel;
  if (parallel && !right_renderer_) {
    right_renderer_ = std::make_unique<StereoRenderer>(world_, config_, 0);
    right_radiance_.resize(radiance_.size());
  }
}

double StereoRenderer::exposure_s() const {
  return std::min(config_.exposure_per_gain_s * gain_, 1.0 / config_.rate_hz);
}

void StereoRenderer::render_blurred(const Transform& T0, const Transform& T1, float* out) {
  if ((T1.r() - T0.r()).squaredNorm() < 1e-12) {
    render_radiance(T0, out);
    return;
  }
  const int n = config_.blur_samples;
  const std::size_t size = radiance_.size();
  std::fill(out, out + size, 0.0f);
  for (int i = 0; i < n; ++i) {
    const double alpha = static_cast<double>(i) / (n - 1);
    render_radiance(Transform::interpolate(T0, T1, alpha), scratch_.data());
    for (std::size_t j = 0; j < size; ++j) {
      out[j] += scratch_[j] / static_cast<float>(n);
    }
  }
}

void StereoRenderer::expose(const float* radiance, uint8_t* out) {
  const std::size_t size = radiance_.size();
  // The scene's brightness (the lighting's exposure_ev) times the light and the camera's gain.
  const float g = static_cast<float>(gain_ * illumination_ * world_.radiance_scale());
  const float read2 = static_cast<float>(config_.read_noise_dn * config_.read_noise_dn);
  const float shot = static_cast<float>(config_.shot_noise_gain);
  std::uniform_int_distribution<std::size_t> offset(0, normal_table_.size() - size - 1);
  const float* noise = normal_table_.data() + offset(rng_);
  for (std::size_t i = 0; i < size; ++i) {
    const float signal = g * radiance[i];
    const float sigma = std::sqrt(read2 + shot * std::max(signal, 0.0f));
    out[i] = static_cast<uint8_t>(std::clamp(signal + sigma * noise[i] + 0.5f, 0.0f, 255.0f));
  }
}

void StereoRenderer::render_pair(const Transform& T_world_left, const Transform& T_world_left_end,
                                 double dt_s, uint8_t* left, uint8_t* right) {
  // Light: a slow Ornstein-Uhlenbeck process (clouds); exposure: the camera's auto-exposure
  // steering the mean grey level towards its target with a first-order lag.
  std::normal_distribution<double> n01(0.0, 1.0);
  const double a = std::exp(-dt_s / config_.illumination_tau_s);
  const double log_light =
      std::log(illumination_) * a + config_.illumination_sigma * std::sqrt(1.0 - a * a) * n01(rng_);
  illumination_ = std::exp(log_light);

  const Transform T_left_right(Eigen::Matrix3d::Identity(),
                               Eigen::Vector3d(config_.baseline_m, 0.0, 0.0));
  render_blurred(T_world_left, T_world_left_end, radiance_.data());
  double mean = 0.0;
  for (std::size_t i = 0; i < radiance_.size(); i += 7) {
    mean += radiance_[i];
  }
  mean /= static_cast<double>((radiance_.size() + 6) / 7);
  const double wanted =
      config_.exposure_target / std::max(mean * illumination_ * world_.radiance_scale(), 1.0);
  if (first_) {
    gain_ = wanted;
    first_ = false;
  } else {
    const double b = 1.0 - std::exp(-dt_s / config_.exposure_tau_s);
    gain_ += b * (wanted - gain_);
  }
  if (parallel_) {
    // The right eye on a second thread while the left is exposed; the noise stays
    // deterministic because each eye draws its offset into the table before the split.
    std::thread right_eye([&] {
      right_renderer_->render_blurred(T_world_left * T_left_right, T_world_left_end * T_left_right,
                                      right_radiance_.data());
    });
    expose(radiance_.data(), left);
    right_eye.join();
    expose(right_radiance_.data(), right);
    return;
  }
  expose(radiance_.data(), left);
  render_blurred(T_world_left * T_left_right, T_world_left_end * T_left_right, radiance_.data());
  expose(radiance_.data(), right);
}

}  // namespace homeward::hil

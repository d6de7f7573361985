// The village, the field and the camera: what perception sees must be geometrically right
// (stereo disparity equals fx b / depth), the world the same for the same seed, and the light
// separate from the scene.

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "homeward/common/camera_mount.hpp"
#include "homeward/hil/stereo_renderer.hpp"
#include "homeward/hil/texture.hpp"
#include "homeward/hil/world.hpp"

namespace homeward::hil {
namespace {

const std::vector<Eigen::Vector2d> kRoute = {{0, 0}, {60, 0}, {60, 40}};

WorldConfig small_world() {
  WorldConfig c;
  c.margin_m = 20.0;
  c.texel_m = 0.05;
  return c;
}

TEST(FractalNoise, HasZeroMeanAndUnitDeviation) {
  std::mt19937 rng(3);
  const auto v = fractal_noise(512, 256, 64.0, 8, 0.8, rng);
  const double mean = std::accumulate(v.begin(), v.end(), 0.0) / v.size();
  double var = 0.0;
  for (float x : v) {
    var += (x - mean) * (x - mean);
  }
  EXPECT_NEAR(mean, 0.0, 1e-3);
  EXPECT_NEAR(std::sqrt(var / v.size()), 1.0, 1e-3);
}

TEST(Texture, PyramidLevelsKeepTheMeanAndFilteringBlursFineDetail) {
  // A one-texel checkerboard: unfiltered it alternates 0/255, at a footprint of 4 texels the
  // sample is its mean, as a lens averaging the detail would see it.
  std::vector<uint8_t> px(64 * 64);
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 64; ++x) {
      px[y * 64 + x] = ((x + y) % 2) ? 255 : 0;
    }
  }
  const Texture t(64, 64, px);
  EXPECT_EQ(t.levels(), 7);
  EXPECT_NEAR(t.sample(10.5f, 10.5f, 1.0f), 0.0f, 1.0f);
  EXPECT_NEAR(t.sample(10.5f, 11.5f, 1.0f), 255.0f, 1.0f);
  EXPECT_NEAR(t.sample(10.3f, 11.7f, 4.0f), 127.5f, 2.0f);
}

TEST(World, IsTheSameForTheSameSeedAndKeepsTheAlleysClear) {
  const World a(small_world(), Lighting{}, 5, kRoute);
  const World b(small_world(), Lighting{}, 5, kRoute);
  const World c(small_world(), Lighting{}, 6, kRoute);
  ASSERT_EQ(a.containers().size(), b.containers().size());
  ASSERT_GT(a.containers().size(), 10u);
  for (std::size_t i = 0; i < a.containers().size(); ++i) {
    EXPECT_EQ(a.containers()[i].centre, b.containers()[i].centre);
  }
  EXPECT_NE(a.containers().front().centre, c.containers().front().centre);
  // No wall within the alley's half-width of the route at flying height either way.
  for (double s = 0.0; s <= 100.0; s += 0.5) {
    const Eigen::Vector2d p = s <= 60.0 ? Eigen::Vector2d(s, 0.0) : Eigen::Vector2d(60.0, s - 60.0);
    EXPECT_FALSE(a.collides(Eigen::Vector3d(p.x(), p.y(), 1.0))) << "at " << p.transpose();
  }
}

// Sum of absolute differences between left row and right row shifted by d (sub-pixel by linear
// interpolation), over the central block.
double sad(const std::vector<uint8_t>& l, const std::vector<uint8_t>& r, int w, int h, double d,
           int half_w = 60, int half_h = 40) {
  double sum = 0.0;
  for (int y = h / 2 - half_h; y < h / 2 + half_h; ++y) {
    for (int x = w / 2 - half_w; x < w / 2 + half_w; ++x) {
      const double xr = x - d;
      const int x0 = static_cast<int>(std::floor(xr));
      const double f = xr - x0;
      const double v = (1 - f) * r[y * w + x0] + f * r[y * w + x0 + 1];
      sum += std::abs(l[y * w + x] - v);
    }
  }
  return sum;
}

// The ground's texels as a vector, and their mean absolute difference from another's.
std::vector<uint8_t> ground_of(const World& w) {
  const auto* p = w.ground().data();
  return {p, p + static_cast<std::size_t>(w.ground().width()) * w.ground().height()};
}

double mean_abs_difference(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  double sum = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sum += std::abs(static_cast<int>(a[i]) - static_cast<int>(b[i]));
  }
  return sum / static_cast<double>(a.size());
}

TEST(World, TheSunMovesTheShadowsAndTheShadingButNothingElse) {
  World w(small_world(), Lighting{}, 5, kRoute);
  const auto before = ground_of(w);
  const std::vector<Face> faces = w.faces();
  Lighting moved;
  moved.sun_azimuth_deg += 45.0;
  w.set_lighting(moved);
  const auto after = ground_of(w);
  ASSERT_EQ(after.size(), before.size());
  std::size_t changed = 0;
  for (std::size_t i = 0; i < after.size(); ++i) {
    changed += after[i] != before[i];
  }
  // The shadows moved: some ground changed, most of it (the open grass) did not.
  EXPECT_GT(changed, after.size() / 200);
  EXPECT_LT(changed, after.size() / 4);
  int shading_changed = 0;
  for (std::size_t i = 0; i < faces.size(); ++i) {
    EXPECT_EQ(w.faces()[i].origin, faces[i].origin);
    shading_changed += w.faces()[i].brightness != faces[i].brightness;
  }
  EXPECT_GT(shading_changed, 0);
  // Back to the first light: the very same scene.
  w.set_lighting(Lighting{});
  EXPECT_EQ(ground_of(w), before);
}

TEST(World, TheGrasslandIsAFieldWithBushesAndAFenceNotAVillage) {
  WorldConfig field = small_world();
  field.kind = "grassland";
  const World grass(field, Lighting{}, 5, kRoute);
  const World village(small_world(), Lighting{}, 5, kRoute);
  // Nothing taller than a bush; the fence's posts 3 m apart along the first leg.
  int posts = 0;
  for (const auto& c : grass.containers()) {
    EXPECT_LT(c.height, 1.7);
    posts += c.length < 0.2;
  }
  EXPECT_GE(posts, 20);
  // Texture where features come from: the grass's local contrast (the mean absolute difference
  // of neighbouring texels at 0.2 m) is well under the village lawn's.
  auto contrast = [](const World& w) {
    const auto g = ground_of(w);
    const std::vector<uint8_t> shifted(g.begin() + 4, g.end());
    return mean_abs_difference(shifted, g);
  };
  EXPECT_LT(contrast(grass), 0.7 * contrast(village))
      << "grass " << contrast(grass) << ", village " << contrast(village);
  // Its micro-relief is shaded by the sun: moving the sun changes most of the field, where on the
  // village lawn only the shadows move.
  World relit = grass;
  Lighting moved;
  moved.sun_azimuth_deg += 45.0;
  relit.set_lighting(moved);
  const auto before = ground_of(grass), after = ground_of(relit);
  std::size_t changed = 0;
  for (std::size_t i = 0; i < after.size(); ++i) {
    changed += std::abs(static_cast<int>(after[i]) - static_cast<int>(before[i])) >= 3;
  }
  EXPECT_GT(changed, after.size() / 3);
}

TEST(StereoRenderer, ADarkerSceneExposesLongerAndSoBlursMore) {
  // Two stops less light: the auto-exposure's gain, and with blur_from_exposure the exposure
  // time the frame is smeared over, four times as long.
  World world(small_world(), Lighting{}, 5, kRoute);
  CameraConfig cam;
  cam.blur_from_exposure = true;
  const Eigen::Matrix3d C = rotation_from_euler(0.0, M_PI / 2, 0.0) * C_mount_sensor();
  const Transform T(C, Eigen::Vector3d(30.0, 0.0, 10.0));
  std::vector<uint8_t> left(cam.width * cam.height), right(left.size());
  StereoRenderer bright(world, cam, 1);
  bright.render_pair(T, T, 1.0 / 15, left.data(), right.data());
  Lighting dusk;
  dusk.exposure_ev = -2.0;
  world.set_lighting(dusk);
  StereoRenderer dark(world, cam, 1);
  dark.render_pair(T, T, 1.0 / 15, left.data(), right.data());
  EXPECT_NEAR(dark.exposure_s() / bright.exposure_s(), 4.0, 0.05);
  EXPECT_EQ(dark.blur_s(), dark.exposure_s());
  EXPECT_LE(dark.exposure_s(), 1.0 / cam.rate_hz);
}

TEST(StereoRenderer, DisparityOverFlatGroundIsFocalTimesBaselineOverDepth) {
  const World world(small_world(), Lighting{}, 5, kRoute);
  CameraConfig cam;
  cam.read_noise_dn = 0.0;
  cam.shot_noise_gain = 0.0;
  StereoRenderer renderer(world, cam, 1);
  // Looking straight down from 10 m over open grass (away from containers).
  const Eigen::Matrix3d C = rotation_from_euler(0.0, M_PI / 2, 0.0) * C_mount_sensor();
  const Transform T(C, Eigen::Vector3d(30.0, 0.0, 10.0));
  std::vector<uint8_t> left(cam.width * cam.height), right(left.size());
  renderer.render_pair(T, T, 1.0 / 15, left.data(), right.data());
  double best = 1e18, best_d = 0.0;
  for (double d = 0.0; d <= 10.0; d += 0.05) {
    const double e = sad(left, right, cam.width, cam.height, d);
    if (e < best) {
      best = e;
      best_d = d;
    }
  }
  EXPECT_NEAR(best_d, cam.fx * cam.baseline_m / 10.0, 0.15);
}

TEST(StereoRenderer, ContainersAppearWherePinholeProjectionPutsThem) {
  const World world(small_world(), Lighting{}, 5, kRoute);
  CameraConfig cam;
  cam.read_noise_dn = 0.0;
  cam.shot_noise_gain = 0.0;
  StereoRenderer renderer(world, cam, 1);
  const Container& box = world.containers().front();
  // Straight above the roof's centre at 10 m: the image centre is roof; the depth there is
  // 10 - height, so the roof's disparity is larger than the ground's.
  const Eigen::Matrix3d C = rotation_from_euler(0.0, M_PI / 2, 0.0) * C_mount_sensor();
  const Transform T(C, Eigen::Vector3d(box.centre.x(), box.centre.y(), 10.0));
  std::vector<uint8_t> left(cam.width * cam.height), right(left.size());
  renderer.render_pair(T, T, 1.0 / 15, left.data(), right.data());
  double best = 1e18, best_d = 0.0;
  for (double d = 0.0; d <= 12.0; d += 0.05) {
    const double e = sad(left, right, cam.width, cam.height, d, 30, 20);
    if (e < best) {
      best = e;
      best_d = d;
    }
  }
  EXPECT_NEAR(best_d, cam.fx * cam.baseline_m / (10.0 - box.height), 0.2);
}

}  // namespace
}  // namespace homeward::hil

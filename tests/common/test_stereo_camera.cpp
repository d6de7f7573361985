// The rectified stereo model under resizing: the images scale, the scene does not. A point seen
// at a pixel of the original images is seen at the same place in the resized ones (pixel
// areas scale about their centres), its depth from disparity is unchanged, the baseline is
// the rig's, and resizing there and back returns the original camera.

#include <gtest/gtest.h>

#include <random>

#include "homeward/common/stereo_camera.hpp"

namespace homeward {
namespace {

struct Pixel {
  double u, v, disparity;
};

// Pinhole projection of p (left camera frame, z forward) into the rectified pair.
Pixel project(const StereoCamera& c, double x, double y, double z) {
  return {c.fx * x / z + c.cx, c.fy * y / z + c.cy, c.fx * c.baseline_m / z};
}

TEST(StereoCamera, ResizingMovesEveryPointWithItsPixelAndKeepsItsDepth) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const int w = 320 + static_cast<int>(960 * unit(rng));
    const int h = 240 + static_cast<int>(480 * unit(rng));
    const StereoCamera c{300.0 + 600.0 * unit(rng),
                         300.0 + 600.0 * unit(rng),
                         w * unit(rng),
                         h * unit(rng),
                         0.05 + 0.5 * unit(rng),
                         w,
                         h};
    const int w2 = 64 + static_cast<int>(1216 * unit(rng));
    const int h2 = 64 + static_cast<int>(656 * unit(rng));
    const StereoCamera r = c.resized(w2, h2);
    EXPECT_EQ(r.width, w2);
    EXPECT_EQ(r.height, h2);
    EXPECT_DOUBLE_EQ(r.baseline_m, c.baseline_m) << "resizing the images moved the right eye";
    const double x = -5.0 + 10.0 * unit(rng), y = -3.0 + 6.0 * unit(rng);
    const double z = 1.0 + 60.0 * unit(rng);
    const Pixel p = project(c, x, y, z);
    const Pixel q = project(r, x, y, z);
    // The same place in the image: the fraction of the image's width (and height) from its
    // left (top) edge, pixel areas counted from their edges.
    EXPECT_NEAR((q.u + 0.5) / w2, (p.u + 0.5) / w, 1e-9);
    EXPECT_NEAR((q.v + 0.5) / h2, (p.v + 0.5) / h, 1e-9);
    EXPECT_NEAR(r.fx * r.baseline_m / q.disparity, z, 1e-9 * z) << "the depth changed";
    const StereoCamera back = r.resized(w, h);
    EXPECT_NEAR(back.fx, c.fx, 1e-9 * c.fx);
    EXPECT_NEAR(back.fy, c.fy, 1e-9 * c.fy);
    EXPECT_NEAR(back.cx, c.cx, 1e-9 * w);
    EXPECT_NEAR(back.cy, c.cy, 1e-9 * h);
  }
}

}  // namespace
}  // namespace homeward

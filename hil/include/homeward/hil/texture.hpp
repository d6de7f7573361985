#pragma once
// A grayscale texture with its mip pyramid, sampled trilinearly so that the rendered images
// neither alias (a texel smaller than a pixel is averaged, as a real lens and sensor would) nor
// shimmer from frame to frame. The generators make multi-scale value noise: octaves of random
// lattices, interpolated, so there is detail at every scale from metres down to the texel and no
// tile repeats.

#include <cstdint>
#include <random>
#include <vector>

namespace homeward::hil {

class Texture {
 public:
  Texture() = default;
  /// Takes level 0 (width x height, row-major) and builds the pyramid (2x2 box filter).
  Texture(int width, int height, std::vector<uint8_t> level0);

  int width() const { return levels_.empty() ? 0 : levels_[0].width; }
  int height() const { return levels_.empty() ? 0 : levels_[0].height; }
  int levels() const { return static_cast<int>(levels_.size()); }
  const uint8_t* data(int level = 0) const { return levels_[level].pixels.data(); }

  /// The value at texel coordinates (x, y) of level 0 (clamped to the edge), for a footprint of
  /// `footprint` level-0 texels per pixel (1: no filtering).
  float sample(float x, float y, float footprint) const;
  /// Bilinear sample of one level, coordinates in that level's texels; wraps around.
  float sample_level_wrapped(int level, float x, float y) const;

 private:
  struct Level {
    int width = 0;
    int height = 0;
    std::vector<uint8_t> pixels;
  };
  float bilinear(const Level& l, float x, float y) const;
  /// The bilinear blend of the four texels (x0..x1, y0..y1) at fractions fx, fy.
  static float blend(const Level& l, int x0, int y0, int x1, int y1, float fx, float fy);
  std::vector<Level> levels_;
};

/// Fractal value noise: sum over octaves of random lattices (cubic interpolation), the coarsest
/// with cells of `largest_cell` texels, each octave half the cell and `persistence` times the
/// amplitude of the one before. Values around 0 with unit standard deviation, row-major.
std::vector<float> fractal_noise(int width, int height, double largest_cell, int octaves,
                                 double persistence, std::mt19937& rng);

/// Maps float values to 0..255 as mean + gain * v, clamped.
std::vector<uint8_t> to_bytes(const std::vector<float>& v, float mean, float gain);

}  // namespace homeward::hil

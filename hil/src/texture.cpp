#include "homeward/hil/texture.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace homeward::hil {

Texture::Texture(int width, int height, std::vector<uint8_t> level0) {
  levels_.push_back(Level{width, height, std::move(level0)});
  while (levels_.back().width > 1 && levels_.back().height > 1) {
    const Level& p = levels_.back();
    Level l;
    l.width = std::max(1, p.width / 2);
    l.height = std::max(1, p.height / 2);
    l.pixels.resize(static_cast<std::size_t>(l.width) * l.height);
    for (int y = 0; y < l.height; ++y) {
      const uint8_t* r0 = &p.pixels[static_cast<std::size_t>(2 * y) * p.width];
      const uint8_t* r1 = r0 + (2 * y + 1 < p.height ? p.width : 0);
      for (int x = 0; x < l.width; ++x) {
        const int x1 = std::min(2 * x + 1, p.width - 1);
        l.pixels[static_cast<std::size_t>(y) * l.width + x] =
            static_cast<uint8_t>((r0[2 * x] + r0[x1] + r1[2 * x] + r1[x1] + 2) / 4);
      }
    }
    levels_.push_back(std::move(l));
  }
}

float Texture::blend(const Level& l, int x0, int y0, int x1, int y1, float fx, float fy) {
  const uint8_t* r0 = &l.pixels[static_cast<std::size_t>(y0) * l.width];
  const uint8_t* r1 = &l.pixels[static_cast<std::size_t>(y1) * l.width];
  const float a = static_cast<float>(r0[x0]) + fx * static_cast<float>(r0[x1] - r0[x0]);
  const float b = static_cast<float>(r1[x0]) + fx * static_cast<float>(r1[x1] - r1[x0]);
  return a + fy * (b - a);
}

float Texture::bilinear(const Level& l, float x, float y) const {
  x = std::clamp(x - 0.5f, 0.0f, static_cast<float>(l.width - 1));
  y = std::clamp(y - 0.5f, 0.0f, static_cast<float>(l.height - 1));
  const int x0 = static_cast<int>(x);
  const int y0 = static_cast<int>(y);
  const int x1 = std::min(x0 + 1, l.width - 1);
  const int y1 = std::min(y0 + 1, l.height - 1);
  return blend(l, x0, y0, x1, y1, x - static_cast<float>(x0), y - static_cast<float>(y0));
}

float Texture::sample_level_wrapped(int level, float x, float y) const {
  const Level& l = levels_[static_cast<std::size_t>(level)];
  const float w = static_cast<float>(l.width);
  const float h = static_cast<float>(l.height);
  x -= 0.5f;
  y -= 0.5f;
  x -= std::floor(x / w) * w;
  y -= std::floor(y / h) * h;
  const int x0 = std::min(static_cast<int>(x), l.width - 1);
  const int y0 = std::min(static_cast<int>(y), l.height - 1);
  const int x1 = x0 + 1 == l.width ? 0 : x0 + 1;
  const int y1 = y0 + 1 == l.height ? 0 : y0 + 1;
  return blend(l, x0, y0, x1, y1, x - static_cast<float>(x0), y - static_cast<float>(y0));
}

float Texture::sample(float x, float y, float footprint) const {
  // Level of detail as graphics hardware picks it: log2 of the footprint, blended between the
  // two nearest levels.
  const float lod = footprint > 1.0f ? std::log2(footprint) : 0.0f;
  const int top = levels() - 1;
  const int l0 = std::min(static_cast<int>(lod), top);
  const int l1 = std::min(l0 + 1, top);
  const float f = std::min(lod - static_cast<float>(l0), 1.0f);
  const float s0 = 1.0f / static_cast<float>(1 << l0);
  const float a = bilinear(levels_[static_cast<std::size_t>(l0)], x * s0, y * s0);
  if (f <= 0.0f || l1 == l0) {
    return a;
  }
  const float s1 = 0.5f * s0;
  const float b = bilinear(levels_[static_cast<std::size_t>(l1)], x * s1, y * s1);
  return a + f * (b - a);
}

namespace {

// xorshift64*: fast and good enough for texture noise (not for statistics).
struct FastRng {
  uint64_t state;
  uint64_t next() {
    state ^= state >> 12;
    state ^= state << 25;
    state ^= state >> 27;
    return state * 2685821657736338717ull;
  }
  // Sum of two uniforms on [-1, 1]: a triangular variate, variance 2/3.
  float symmetric() {
    const uint64_t r = next();
    const float a = static_cast<float>(r & 0xFFFFFF) * (1.0f / 8388608.0f) - 1.0f;
    const float b = static_cast<float>((r >> 24) & 0xFFFFFF) * (1.0f / 8388608.0f) - 1.0f;
    return a + b;
  }
};

void add_noise(cv::Mat& m, float amplitude, FastRng& rng) {
  for (int y = 0; y < m.rows; ++y) {
    float* row = m.ptr<float>(y);
    for (int x = 0; x < m.cols; ++x) {
      row[x] += amplitude * rng.symmetric();
    }
  }
}

}  // namespace

std::vector<float> fractal_noise(int width, int height, double largest_cell, int octaves,
                                 double persistence, std::mt19937& rng) {
  // A noise pyramid, synthesised from the coarsest level down: each level is the one above
  // upsampled (pyrUp's 5-tap Gaussian interpolation) plus fresh white noise, so octave k
  // contributes detail at cells of largest_cell / 2^k texels. Costs about 1.3 full-size passes.
  FastRng fast{(static_cast<uint64_t>(rng()) << 32) ^ rng() ^ 0x9E3779B97F4A7C15ull};
  const int ups = std::max(0, static_cast<int>(std::floor(std::log2(std::max(largest_cell, 1.0)))));
  const int scale = 1 << ups;
  cv::Mat cur((height + scale - 1) / scale + 2, (width + scale - 1) / scale + 2, CV_32F,
              cv::Scalar(0));
  add_noise(cur, 1.0f, fast);
  double amplitude = 1.0;
  for (int level = ups - 1, octave = 1; level >= 0; --level, ++octave) {
    cv::Mat next;
    cv::pyrUp(cur, next, cv::Size(cur.cols * 2, cur.rows * 2));
    amplitude *= persistence;
    if (octave < octaves) {
      // pyrUp spreads each sample over its 2x2 children: restore the octave's own amplitude.
      add_noise(next, static_cast<float>(amplitude), fast);
    }
    cur = next;
  }
  cv::Mat crop = cur(cv::Rect(0, 0, width, height));
  cv::Scalar mean, stddev;
  cv::meanStdDev(crop, mean, stddev);
  const float inv = static_cast<float>(1.0 / std::max(stddev[0], 1e-9));
  std::vector<float> out(static_cast<std::size_t>(width) * height);
  for (int y = 0; y < height; ++y) {
    const float* row = crop.ptr<float>(y);
    float* dst = &out[static_cast<std::size_t>(y) * width];
    for (int x = 0; x < width; ++x) {
      dst[x] = (row[x] - static_cast<float>(mean[0])) * inv;
    }
  }
  return out;
}

std::vector<uint8_t> to_bytes(const std::vector<float>& v, float mean, float gain) {
  std::vector<uint8_t> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    out[i] = static_cast<uint8_t>(std::clamp(mean + gain * v[i], 0.0f, 255.0f));
  }
  return out;
}

}  // namespace homeward::hil

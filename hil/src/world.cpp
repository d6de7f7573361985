#include "homeward/hil/world.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

namespace homeward::hil {

namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

void WorldConfig::read(const ConfigNode& n) {
  n.read("texel_m", texel_m);
  n.read("wall_texel_m", wall_texel_m);
  n.read("margin_m", margin_m);
  n.read("alley_half_width_m", alley_half_width_m);
  n.read("row_gap_min_m", row_gap_min_m);
  n.read("row_gap_max_m", row_gap_max_m);
  n.read("scatter_per_hectare", scatter_per_hectare);
}

void WorldConfig::validate(const ConfigNode& n) const {
  n.require(texel_m >= 0.01 && texel_m <= 0.5, "texel_m", "must be in [0.01, 0.5]");
  n.require(wall_texel_m >= 0.005 && wall_texel_m <= 0.2, "wall_texel_m",
            "must be in [0.005, 0.2]");
  n.require(margin_m >= 10.0, "margin_m", "must be at least 10 m");
  n.require(alley_half_width_m >= 1.0, "alley_half_width_m", "must be at least 1 m");
  n.require(row_gap_min_m >= 0.0 && row_gap_max_m >= row_gap_min_m, "row_gap_max_m",
            "must be >= row_gap_min_m >= 0");
  n.require(scatter_per_hectare >= 0.0, "scatter_per_hectare", "must be >= 0");
  n.require(kind == "village" || kind == "grassland", "kind", "must be village or grassland");
}

void Lighting::read(const ConfigNode& n) {
  n.read("sun_azimuth_deg", sun_azimuth_deg);
  n.read("sun_elevation_deg", sun_elevation_deg);
  n.read("exposure_ev", exposure_ev);
}

void Lighting::validate(const ConfigNode& n) const {
  n.require(std::isfinite(sun_azimuth_deg) && std::abs(sun_azimuth_deg) <= 360.0, "sun_azimuth_deg",
            "must be in [-360, 360] degrees");
  n.require(sun_elevation_deg > 5.0 && sun_elevation_deg <= 90.0, "sun_elevation_deg",
            "must be in (5, 90]");
  n.require(std::abs(exposure_ev) <= 4.0, "exposure_ev", "must be in [-4, 4] stops");
}

Eigen::Vector3d Lighting::sun() const {
  const double az = sun_azimuth_deg * kPi / 180.0;
  const double el = sun_elevation_deg * kPi / 180.0;
  return {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
}

namespace {

// The container's footprint corners, counter-clockwise.
std::array<Eigen::Vector2d, 4> corners(const Container& c) {
  const Eigen::Vector2d a(std::cos(c.yaw), std::sin(c.yaw));
  const Eigen::Vector2d b(-a.y(), a.x());
  const Eigen::Vector2d l = 0.5 * c.length * a;
  const Eigen::Vector2d w = 0.5 * c.width * b;
  return {c.centre - l - w, c.centre + l - w, c.centre + l + w, c.centre - l + w};
}

double distance_to_segment(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                           const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-9), 0.0, 1.0);
  return (a + t * ab - p).norm();
}

double distance_to_route(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& route) {
  double d = route.empty() ? 1e9 : (p - route.front()).norm();
  for (std::size_t i = 1; i < route.size(); ++i) {
    d = std::min(d, distance_to_segment(p, route[i - 1], route[i]));
  }
  return d;
}

bool overlaps(const Container& c, const std::vector<Container>& others) {
  for (const auto& o : others) {
    const double reach = 0.5 * (c.length + o.length) + 0.5;
    if ((c.centre - o.centre).norm() > reach) {
      continue;
    }
    // Separating axes of two rectangles.
    bool separated = false;
    const auto ca = corners(c);
    const auto cb = corners(o);
    for (const double yaw : {c.yaw, c.yaw + kPi / 2, o.yaw, o.yaw + kPi / 2}) {
      const Eigen::Vector2d axis(std::cos(yaw), std::sin(yaw));
      double amin = 1e9, amax = -1e9, bmin = 1e9, bmax = -1e9;
      for (int i = 0; i < 4; ++i) {
        amin = std::min(amin, ca[i].dot(axis));
        amax = std::max(amax, ca[i].dot(axis));
        bmin = std::min(bmin, cb[i].dot(axis));
        bmax = std::max(bmax, cb[i].dot(axis));
      }
      if (amax + 0.3 < bmin || bmax + 0.3 < amin) {
        separated = true;
        break;
      }
    }
    if (!separated) {
      return true;
    }
  }
  return false;
}

}  // namespace

World::World(const WorldConfig& config, const Lighting& lighting, uint32_t seed,
             const std::vector<Eigen::Vector2d>& route)
    : config_(config), lighting_(lighting) {
  Eigen::Vector2d lo(0.0, 0.0), hi(0.0, 0.0);
  for (const auto& p : route) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  ground_origin_ = lo - Eigen::Vector2d::Constant(config.margin_m);
  ground_size_m_ = hi - lo + Eigen::Vector2d::Constant(2.0 * config.margin_m);
  if (config.kind == "grassland") {
    place_grassland_objects(route, seed);
  } else {
    place_containers(route, seed);
  }
  make_ground(route, seed);
  make_walls(seed);
  make_faces();
  shade_ground();
  shade_faces();
}

void World::set_lighting(const Lighting& lighting) {
  lighting_ = lighting;
  shade_ground();
  shade_faces();
}

Eigen::Vector2d World::ground_extent_m() const { return ground_size_m_; }

void World::place_containers(const std::vector<Eigen::Vector2d>& route, uint32_t seed) {
  std::mt19937 rng(seed * 2654435761u + 1);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  auto make = [&](const Eigen::Vector2d& centre, double yaw) {
    Container c;
    const bool forty = u01(rng) < 0.6;
    c.length = forty ? 12.19 : 6.06;
    c.height = forty ? 2.90 : 2.59;
    c.width = 2.44;
    c.centre = centre;
    c.yaw = yaw;
    c.shade = static_cast<float>(0.55 + 0.7 * u01(rng));
    c.atlas_offset = Eigen::Vector2f(static_cast<float>(u01(rng) * 2048.0),
                                     static_cast<float>(u01(rng) * 2048.0));
    return c;
  };
  // Rows along both sides of every leg: the alleys the route follows.
  for (std::size_t i = 1; i < route.size(); ++i) {
    const Eigen::Vector2d a = route[i - 1];
    const Eigen::Vector2d b = route[i];
    const double len = (b - a).norm();
    if (len < 1.0) {
      continue;
    }
    const Eigen::Vector2d dir = (b - a) / len;
    const Eigen::Vector2d left(-dir.y(), dir.x());
    const double yaw = std::atan2(dir.y(), dir.x());
    for (const double side : {-1.0, 1.0}) {
      double s = 3.0 + u01(rng) * config_.row_gap_max_m;
      while (s < len) {
        Container c = make(Eigen::Vector2d::Zero(), yaw);
        const double offset = config_.alley_half_width_m + 0.5 * c.width + u01(rng) * 1.5;
        c.centre = a + dir * (s + 0.5 * c.length) + left * side * offset;
        c.yaw = yaw + (u01(rng) - 0.5) * 0.1;
        if (s + c.length < len + 2.0 &&
            distance_to_route(c.centre, route) > config_.alley_half_width_m + 0.5 * c.width &&
            !overlaps(c, containers_)) {
          containers_.push_back(c);
        }
        s += c.length + config_.row_gap_min_m +
             u01(rng) * (config_.row_gap_max_m - config_.row_gap_min_m);
      }
    }
  }
  // Scattered yards and stacks elsewhere on the grass.
  const double hectares = ground_size_m_.x() * ground_size_m_.y() / 1e4;
  const int scatter = static_cast<int>(hectares * config_.scatter_per_hectare);
  for (int i = 0; i < scatter; ++i) {
    const Eigen::Vector2d p = ground_origin_ + Eigen::Vector2d(u01(rng) * ground_size_m_.x(),
                                                               u01(rng) * ground_size_m_.y());
    Container c = make(p, u01(rng) * kPi);
    if (distance_to_route(c.centre, route) > config_.alley_half_width_m + 0.5 * c.length + 1.0 &&
        !overlaps(c, containers_)) {
      containers_.push_back(c);
    }
  }
}

namespace {

// Vehicle tracks across the field: pairs of darker ruts 1.6 m apart, a few straight ones across
// the whole field and one that follows the route for a while (farm tracks run where people go).
void add_tracks(cv::Mat& img, const Eigen::Vector2d& origin, double texel,
                const std::vector<Eigen::Vector2d>& route, std::mt19937& rng) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const int rut = std::max(1, static_cast<int>(0.3 / texel));
  auto px = [&](const Eigen::Vector2d& p) {
    const Eigen::Vector2d t = (p - origin) / texel;
    return cv::Point(static_cast<int>(t.x()), static_cast<int>(t.y()));
  };
  auto track = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b, double tone) {
    const Eigen::Vector2d d = (b - a).normalized();
    const Eigen::Vector2d side(-d.y(), d.x());
    for (const double o : {-0.8, 0.8}) {
      cv::line(img, px(a + o * side), px(b + o * side), cv::Scalar(105.0 - tone), rut, cv::LINE_AA);
    }
  };
  const Eigen::Vector2d size(img.cols * texel, img.rows * texel);
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector2d c = origin + Eigen::Vector2d(u01(rng) * size.x(), u01(rng) * size.y());
    const double yaw = u01(rng) * kPi;
    const Eigen::Vector2d d(std::cos(yaw), std::sin(yaw));
    track(c - 400.0 * d, c + 400.0 * d, 10.0 + 8.0 * u01(rng));
  }
  if (route.size() >= 2) {
    const Eigen::Vector2d a = route[0], b = route[1];
    const Eigen::Vector2d side = Eigen::Vector2d(-(b - a).y(), (b - a).x()).normalized();
    track(a + 6.0 * side, b + 6.0 * side, 12.0);
  }
  cv::GaussianBlur(img, img, cv::Size(0, 0), 0.08 / texel);
}

}  // namespace

void World::place_grassland_objects(const std::vector<Eigen::Vector2d>& route, uint32_t seed) {
  // A few bushes (dark, a metre or two across) scattered away from the route, and a fence of
  // posts 3 m apart along the first leg, 12 m to its left: the field's only relief.
  std::mt19937 rng(seed * 2654435761u + 5);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double hectares = ground_size_m_.x() * ground_size_m_.y() / 1e4;
  for (int i = 0; i < static_cast<int>(hectares * 4.0); ++i) {
    Container b;
    b.centre = ground_origin_ +
               Eigen::Vector2d(u01(rng) * ground_size_m_.x(), u01(rng) * ground_size_m_.y());
    b.yaw = u01(rng) * kPi;
    b.length = 0.8 + 1.7 * u01(rng);
    b.width = 0.6 + 1.2 * u01(rng);
    b.height = 0.6 + 1.0 * u01(rng);
    b.shade = static_cast<float>(0.35 + 0.25 * u01(rng));
    b.atlas_offset = Eigen::Vector2f(static_cast<float>(u01(rng) * 2048.0),
                                     static_cast<float>(u01(rng) * 2048.0));
    if (distance_to_route(b.centre, route) > config_.alley_half_width_m + b.length &&
        !overlaps(b, containers_)) {
      containers_.push_back(b);
    }
  }
  if (route.size() < 2) {
    return;
  }
  const Eigen::Vector2d a = route[0], d = (route[1] - route[0]).normalized();
  const Eigen::Vector2d left(-d.y(), d.x());
  const double length = (route[1] - route[0]).norm();
  for (double s = -10.0; s < length + 10.0; s += 3.0) {
    Container post;
    post.centre = a + s * d + 12.0 * left;
    post.yaw = std::atan2(d.y(), d.x());
    post.length = post.width = 0.12;
    post.height = 1.3;
    post.shade = 0.7f;
    post.atlas_offset = Eigen::Vector2f(static_cast<float>(s * 37.0), 100.0f);
    if (distance_to_route(post.centre, route) > 2.0) {
      containers_.push_back(post);
    }
  }
}

void World::make_ground(const std::vector<Eigen::Vector2d>& route, uint32_t seed) {
  std::mt19937 rng(seed * 40503u + 7);
  const int w = static_cast<int>(std::ceil(ground_size_m_.x() / config_.texel_m));
  const int h = static_cast<int>(std::ceil(ground_size_m_.y() / config_.texel_m));
  const double texel = config_.texel_m;
  // Grass: metre-scale patches of growth down to centimetre grain, in one noise pyramid. The
  // field at Suffield is mown prairie grass: a third of the village lawn's contrast.
  const bool field = config_.kind == "grassland";
  std::vector<float> noise = fractal_noise(w, h, 16.0 / texel, 12, 0.84, rng);
  cv::Mat img(h, w, CV_32F, noise.data());  // works in place on the noise
  img = img * (field ? 24.0f : 30.0f) + 105.0f;
  // Stones, molehills, bare earth and bushes: blobs of random size and tone, the corners that
  // feature detectors lock on to; on the field, few and faint.
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double per_m2 = field ? 0.35 : 0.6;
  const double tone_min = field ? 15.0 : 20.0, tone_span = field ? 30.0 : 40.0;
  const int blobs = static_cast<int>(ground_size_m_.x() * ground_size_m_.y() * per_m2);
  for (int i = 0; i < blobs; ++i) {
    const cv::Point centre(static_cast<int>(u01(rng) * w), static_cast<int>(u01(rng) * h));
    const double r_m = 0.05 + 0.3 * std::pow(u01(rng), 3.0);
    const int r = std::max(1, static_cast<int>(r_m / texel));
    const double tone = (u01(rng) < 0.5 ? -1.0 : 1.0) * (tone_min + tone_span * u01(rng));
    cv::ellipse(img, centre, cv::Size(r, std::max(1, static_cast<int>(r * (0.5 + u01(rng))))),
                u01(rng) * 180.0, 0, 360, cv::Scalar(105.0 + tone), cv::FILLED, cv::LINE_AA);
  }
  if (field) {
    add_tracks(img, ground_origin_, texel, route, rng);
  }
  if (field) {
    make_relief(w, h, rng);
  }
  ground_albedo_.resize(static_cast<std::size_t>(w) * h);
  for (int y = 0; y < h; ++y) {
    const float* row = img.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      ground_albedo_[static_cast<std::size_t>(y) * w + x] = row[x];
    }
  }
}

void World::make_relief(int w, int h, std::mt19937& rng) {
  // The field's micro-relief: tussocks and hollows from 5 cm to a few metres, as slopes (the
  // height field's gradient, stored in 1/100 units), so that grass is shaded by
  // the sun as it is in the field: moving the sun changes how every patch looks, not only where
  // the shadows of the few things standing on it fall.
  const std::vector<float> height = fractal_noise(w, h, 2.0 / config_.texel_m, 5, 0.7, rng);
  relief_x_.assign(static_cast<std::size_t>(w) * h, 0);
  relief_y_.assign(relief_x_.size(), 0);
  for (int y = 1; y + 1 < h; ++y) {
    for (int x = 1; x + 1 < w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * w + x;
      const float gx = 0.5f * (height[i + 1] - height[i - 1]);
      const float gy = 0.5f * (height[i + w] - height[i - w]);
      relief_x_[i] = static_cast<int8_t>(std::clamp(gx * 100.0f, -127.0f, 127.0f));
      relief_y_[i] = static_cast<int8_t>(std::clamp(gy * 100.0f, -127.0f, 127.0f));
    }
  }
}

float World::relief_shading(int8_t slope_x, int8_t slope_y, const Eigen::Vector3d& sun) {
  // Lambert with sky light on the tilted patch, relative to flat ground under the same sun.
  const Eigen::Vector3d n = Eigen::Vector3d(-slope_x / 100.0, -slope_y / 100.0, 1.0).normalized();
  return static_cast<float>((0.45 + 0.55 * std::max(0.0, n.dot(sun))) / (0.45 + 0.55 * sun.z()));
}

void World::shade_ground() {
  // Soft shadows of everything standing on the ground, cast away from the sun.
  const double texel = config_.texel_m;
  const int w = static_cast<int>(std::ceil(ground_size_m_.x() / texel));
  const int h = static_cast<int>(std::ceil(ground_size_m_.y() / texel));
  cv::Mat shadow(h, w, CV_8U, cv::Scalar(0));
  const Eigen::Vector3d sun = lighting_.sun();
  // The shadow's reach per metre of height, -sun_xy / sun_z, written as the single bake wrote it
  // (cos, sin over tan) so that the village's shadows land on the very texels they did.
  const double az = lighting_.sun_azimuth_deg * kPi / 180.0;
  const double el = lighting_.sun_elevation_deg * kPi / 180.0;
  const Eigen::Vector2d away = -Eigen::Vector2d(std::cos(az), std::sin(az)) / std::tan(el);
  auto to_px = [&](const Eigen::Vector2d& p) {
    const Eigen::Vector2d t = (p - ground_origin_) / texel;
    return cv::Point(static_cast<int>(t.x()), static_cast<int>(t.y()));
  };
  for (const auto& c : containers_) {
    const auto k = corners(c);
    std::vector<cv::Point> hull_in;
    for (const auto& p : k) {
      hull_in.push_back(to_px(p));
      hull_in.push_back(to_px(p + away * c.height));
    }
    std::vector<cv::Point> hull;
    cv::convexHull(hull_in, hull);
    cv::fillConvexPoly(shadow, hull, cv::Scalar(255), cv::LINE_AA);
  }
  const int blur = std::max(3, static_cast<int>(0.3 / texel) | 1);
  cv::GaussianBlur(shadow, shadow, cv::Size(blur, blur), 0);
  std::vector<uint8_t> bytes(ground_albedo_.size());
  for (int y = 0; y < h; ++y) {
    const uint8_t* sh = shadow.ptr<uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * w + x;
      float v = ground_albedo_[i] * (1.0f - 0.45f / 255.0f * static_cast<float>(sh[x]));
      if (!relief_x_.empty()) {
        v *= relief_shading(relief_x_[i], relief_y_[i], sun);
      }
      bytes[i] = static_cast<uint8_t>(std::clamp(v, 0.0f, 255.0f));
    }
  }
  ground_ = Texture(w, h, std::move(bytes));
}

void World::make_walls(uint32_t seed) {
  // Painted corrugated steel: ridges every 0.3 m whose phase and depth wander, rust and dirt
  // streaks that run down the walls, scuffs and labels.
  std::mt19937 rng(seed * 2246822519u + 13);
  const int n = 2048;
  const double texel = config_.wall_texel_m;
  const std::vector<float> stains = fractal_noise(n, n, 2.0 / texel, 6, 0.6, rng);
  // Streaks: noise stretched eight times along the wall's height (the atlas's y axis).
  const std::vector<float> streak_src = fractal_noise(n, n / 8, 0.5 / texel, 4, 0.6, rng);
  cv::Mat streak_small(n / 8, n, CV_32F, const_cast<float*>(streak_src.data()));
  cv::Mat streaks;
  cv::resize(streak_small, streaks, cv::Size(n, n), 0, 0, cv::INTER_LINEAR);
  const std::vector<float> wander = fractal_noise(n, 1, 3.0 / texel, 3, 0.5, rng);
  cv::Mat img(n, n, CV_32F);
  for (int y = 0; y < n; ++y) {
    float* row = img.ptr<float>(y);
    const float* st = streaks.ptr<float>(y);
    for (int x = 0; x < n; ++x) {
      const double phase =
          2.0 * kPi * (x * texel / 0.3) + 0.8 * wander[static_cast<std::size_t>(x)];
      const float ridge = static_cast<float>(std::sin(phase));
      row[x] = 120.0f + 9.0f * ridge + 26.0f * stains[static_cast<std::size_t>(y) * n + x] +
               14.0f * st[x];
    }
  }
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int i = 0; i < 1500; ++i) {
    const cv::Point p(static_cast<int>(u01(rng) * n), static_cast<int>(u01(rng) * n));
    const cv::Size s(static_cast<int>(3 + u01(rng) * 30), static_cast<int>(3 + u01(rng) * 20));
    const double tone = (u01(rng) < 0.5 ? -1.0 : 1.0) * (30.0 + 40.0 * u01(rng));
    if (u01(rng) < 0.5) {
      cv::rectangle(img, cv::Rect(p, s), cv::Scalar(120.0 + tone), cv::FILLED, cv::LINE_AA);
    } else {
      cv::ellipse(img, p, s, u01(rng) * 180.0, 0, 360, cv::Scalar(120.0 + tone), cv::FILLED,
                  cv::LINE_AA);
    }
  }
  std::vector<uint8_t> bytes(static_cast<std::size_t>(n) * n);
  for (int y = 0; y < n; ++y) {
    const float* row = img.ptr<float>(y);
    for (int x = 0; x < n; ++x) {
      bytes[static_cast<std::size_t>(y) * n + x] =
          static_cast<uint8_t>(std::clamp(row[x], 0.0f, 255.0f));
    }
  }
  walls_ = Texture(n, n, std::move(bytes));
}

void World::make_faces() {
  for (const auto& c : containers_) {
    const auto k = corners(c);
    const Eigen::Vector3d up(0.0, 0.0, c.height);
    auto add = [&](const Eigen::Vector3d& o, const Eigen::Vector3d& e1, const Eigen::Vector3d& e2,
                   float offset) {
      Face f;
      f.origin = o;
      f.e1 = e1;
      f.e2 = e2;
      f.normal = e1.cross(e2).normalized();
      f.shade = c.shade;
      f.atlas_offset = c.atlas_offset + Eigen::Vector2f(offset, 0.0f);
      faces_.push_back(f);
    };
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector3d a(k[i].x(), k[i].y(), 0.0);
      const Eigen::Vector3d b(k[(i + 1) % 4].x(), k[(i + 1) % 4].y(), 0.0);
      add(a, b - a, up, static_cast<float>(i * 700));  // outward: corners run counter-clockwise
    }
    const Eigen::Vector3d r0(k[0].x(), k[0].y(), c.height);
    const Eigen::Vector3d r1(k[1].x(), k[1].y(), c.height);
    const Eigen::Vector3d r3(k[3].x(), k[3].y(), c.height);
    add(r0, r1 - r0, r3 - r0, 2900.0f);  // the roof
  }
}

void World::shade_faces() {
  // Lambert with sky light: faces away from the sun still get 35%.
  const Eigen::Vector3d sun = lighting_.sun();
  for (auto& f : faces_) {
    f.brightness = f.shade * static_cast<float>(0.35 + 0.65 * std::max(0.0, f.normal.dot(sun)));
  }
}

bool World::collides(const Eigen::Vector3d& p) const {
  if (p.z() <= 0.0) {
    return true;
  }
  for (const auto& c : containers_) {
    if (p.z() > c.height + 0.3) {
      continue;
    }
    const Eigen::Vector2d d = p.head<2>() - c.centre;
    const Eigen::Vector2d a(std::cos(c.yaw), std::sin(c.yaw));
    if (std::abs(d.dot(a)) < 0.5 * c.length + 0.3 &&
        std::abs(d.x() * -a.y() + d.y() * a.x()) < 0.5 * c.width + 0.3) {
      return true;
    }
  }
  return false;
}

}  // namespace homeward::hil

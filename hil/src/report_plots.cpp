#include "homeward/hil/report_plots.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace homeward::hil {

namespace {

const cv::Scalar kInk(40, 40, 40);
const cv::Scalar kGrid(225, 225, 225);

// A "nice" tick step for a range: 1, 2 or 5 times a power of ten.
double tick_step(double range, int wanted) {
  const double raw = range / std::max(wanted, 1);
  const double mag = std::pow(10.0, std::floor(std::log10(std::max(raw, 1e-12))));
  for (const double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * mag >= raw) {
      return m * mag;
    }
  }
  return 10.0 * mag;
}

std::string number(double v) {
  char buf[32];
  if (std::abs(v) >= 100.0 || v == std::round(v)) {
    std::snprintf(buf, sizeof(buf), "%.0f", v);
  } else {
    std::snprintf(buf, sizeof(buf), "%.1f", v);
  }
  return buf;
}

struct Axes {
  cv::Rect area;
  double x0, x1, y0, y1;
  cv::Point to_px(double x, double y) const {
    const double u = (x - x0) / std::max(x1 - x0, 1e-12);
    const double v = (y - y0) / std::max(y1 - y0, 1e-12);
    return cv::Point(area.x + static_cast<int>(u * area.width),
                     area.y + area.height - static_cast<int>(v * area.height));
  }
};

void draw_axes(cv::Mat& img, const Axes& a, const std::string& title, const std::string& xl,
               const std::string& yl, bool x_ticks = true) {
  const double xs = tick_step(a.x1 - a.x0, 8);
  const double ys = tick_step(a.y1 - a.y0, 6);
  for (double y = std::ceil(a.y0 / ys) * ys; y <= a.y1 + 1e-9; y += ys) {
    const cv::Point p = a.to_px(a.x0, y);
    cv::line(img, p, cv::Point(a.area.x + a.area.width, p.y), kGrid, 1);
    cv::putText(img, number(y), cv::Point(a.area.x - 48, p.y + 5), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                kInk, 1, cv::LINE_AA);
  }
  if (x_ticks) {
    for (double x = std::ceil(a.x0 / xs) * xs; x <= a.x1 + 1e-9; x += xs) {
      const cv::Point p = a.to_px(x, a.y0);
      cv::line(img, p, cv::Point(p.x, a.area.y), kGrid, 1);
      cv::putText(img, number(x), cv::Point(p.x - 12, p.y + 20), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                  kInk, 1, cv::LINE_AA);
    }
  }
  cv::rectangle(img, a.area, kInk, 1);
  cv::putText(img, title, cv::Point(a.area.x + 90, 28), cv::FONT_HERSHEY_SIMPLEX, 0.7, kInk, 2,
              cv::LINE_AA);
  cv::putText(img, xl, cv::Point(a.area.x + a.area.width / 2 - 60, img.rows - 12),
              cv::FONT_HERSHEY_SIMPLEX, 0.5, kInk, 1, cv::LINE_AA);
  cv::putText(img, yl, cv::Point(8, a.area.y - 10), cv::FONT_HERSHEY_SIMPLEX, 0.5, kInk, 1,
              cv::LINE_AA);
}

void legend(cv::Mat& img, const Axes& a, const std::vector<Series>& series) {
  int y = a.area.y + 20;
  for (const auto& s : series) {
    if (s.label.empty()) {
      continue;
    }
    const cv::Scalar c(s.b, s.g, s.r);
    const int x = a.area.x + a.area.width - 230;
    cv::line(img, cv::Point(x, y - 4), cv::Point(x + 24, y - 4), c, 3);
    cv::putText(img, s.label, cv::Point(x + 30, y), cv::FONT_HERSHEY_SIMPLEX, 0.45, kInk, 1,
                cv::LINE_AA);
    y += 20;
  }
}

}  // namespace

void write_line_plot(const std::string& path, const std::string& title, const std::string& x_label,
                     const std::string& y_label, const std::vector<Series>& series, double y_min) {
  cv::Mat img(520, 960, CV_8UC3, cv::Scalar(255, 255, 255));
  Axes a{cv::Rect(70, 50, 860, 420), 1e18, -1e18, y_min, -1e18};
  // Only points with both coordinates, and finite ones (a malformed flight log gives columns of
  // different lengths, or NaN where a field is missing).
  auto usable = [](const Series& s, std::size_t i) {
    return i < s.y.size() && std::isfinite(s.x[i]) && std::isfinite(s.y[i]);
  };
  for (const auto& s : series) {
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!usable(s, i)) {
        continue;
      }
      a.x0 = std::min(a.x0, s.x[i]);
      a.x1 = std::max(a.x1, s.x[i]);
      a.y0 = std::min(a.y0, s.y[i]);
      a.y1 = std::max(a.y1, s.y[i]);
    }
  }
  if (a.x0 > a.x1) {
    a.x0 = 0.0;
    a.x1 = 1.0;
  }
  if (a.y1 <= a.y0) {
    a.y1 = a.y0 + 1.0;
  }
  a.y1 += 0.05 * (a.y1 - a.y0);
  draw_axes(img, a, title, x_label, y_label);
  for (const auto& s : series) {
    const cv::Scalar c(s.b, s.g, s.r);
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!usable(s, i)) {
        continue;
      }
      const cv::Point p = a.to_px(s.x[i], s.y[i]);
      if (s.points) {
        cv::circle(img, p, 2, c, cv::FILLED, cv::LINE_AA);
      } else if (i > 0 && usable(s, i - 1)) {
        cv::line(img, a.to_px(s.x[i - 1], s.y[i - 1]), p, c, 2, cv::LINE_AA);
      }
    }
  }
  legend(img, a, series);
  cv::imwrite(path, img);
}

void write_box_plot(const std::string& path, const std::string& title, const std::string& x_label,
                    const std::string& y_label, const std::vector<std::string>& groups,
                    const std::vector<std::vector<double>>& values) {
  cv::Mat img(520, 960, CV_8UC3, cv::Scalar(255, 255, 255));
  double top = 1.0;
  for (const auto& v : values) {
    for (double x : v) {
      top = std::max(top, x);
    }
  }
  Axes a{cv::Rect(70, 50, 860, 420), 0.0, static_cast<double>(groups.size()), 0.0, top * 1.08};
  draw_axes(img, a, title, x_label, y_label, false);
  for (std::size_t g = 0; g < groups.size(); ++g) {
    std::vector<double> v = g < values.size() ? values[g] : std::vector<double>{};
    const double cx = static_cast<double>(g) + 0.5;
    cv::putText(img, groups[g], cv::Point(a.to_px(cx, 0.0).x - 14, a.area.y + a.area.height + 20),
                cv::FONT_HERSHEY_SIMPLEX, 0.5, kInk, 1, cv::LINE_AA);
    if (v.empty()) {
      continue;
    }
    std::sort(v.begin(), v.end());
    auto q = [&](double f) { return v[static_cast<std::size_t>(f * (v.size() - 1))]; };
    const double q1 = q(0.25), med = q(0.5), q3 = q(0.75);
    const double lo = std::max(v.front(), q1 - 1.5 * (q3 - q1));
    const double hi = std::min(v.back(), q3 + 1.5 * (q3 - q1));
    const cv::Scalar blue(180, 110, 30);
    cv::rectangle(img, a.to_px(cx - 0.25, q3), a.to_px(cx + 0.25, q1), blue, 2);
    cv::line(img, a.to_px(cx - 0.25, med), a.to_px(cx + 0.25, med), cv::Scalar(30, 30, 200), 2);
    cv::line(img, a.to_px(cx, q3), a.to_px(cx, hi), blue, 1);
    cv::line(img, a.to_px(cx, q1), a.to_px(cx, lo), blue, 1);
    cv::line(img, a.to_px(cx - 0.1, hi), a.to_px(cx + 0.1, hi), blue, 1);
    cv::line(img, a.to_px(cx - 0.1, lo), a.to_px(cx + 0.1, lo), blue, 1);
    for (double x : v) {
      if (x < lo || x > hi) {
        cv::circle(img, a.to_px(cx, x), 2, blue, 1, cv::LINE_AA);
      }
    }
  }
  cv::imwrite(path, img);
}

void write_mission_plots(const MissionRecord& r, const CrossTrack& xt,
                         const std::vector<Container>& containers, const std::string& dir) {
  // Top-down map, equal scales on both axes.
  {
    double x0 = 1e18, x1 = -1e18, y0 = 1e18, y1 = -1e18;
    for (const auto& p : r.learned_path) {
      x0 = std::min(x0, p.x());
      x1 = std::max(x1, p.x());
      y0 = std::min(y0, p.y());
      y1 = std::max(y1, p.y());
    }
    for (const auto& t : r.ticks) {
      x0 = std::min(x0, t.p.x());
      x1 = std::max(x1, t.p.x());
      y0 = std::min(y0, t.p.y());
      y1 = std::max(y1, t.p.y());
    }
    if (x0 > x1) {
      x0 = y0 = 0.0;
      x1 = y1 = 1.0;
    }
    x0 -= 20.0;
    x1 += 20.0;
    y0 -= 20.0;
    y1 += 20.0;
    const int width = 1000;
    const double scale = (width - 120) / (x1 - x0);
    const int height = static_cast<int>((y1 - y0) * scale) + 110;
    cv::Mat img(height, width, CV_8UC3, cv::Scalar(236, 245, 236));
    Axes a{cv::Rect(70, 50, width - 120, height - 110), x0, x1, y0, y1};
    draw_axes(img, a, "Learned (blue) and returned (red) paths", "east [m]", "north [m]");
    for (const auto& c : containers) {
      const cv::Point p = a.to_px(c.centre.x(), c.centre.y());
      const cv::RotatedRect rr(
          cv::Point2f(static_cast<float>(p.x), static_cast<float>(p.y)),
          cv::Size2f(static_cast<float>(c.length * scale), static_cast<float>(c.width * scale)),
          static_cast<float>(-c.yaw * 180.0 / M_PI));
      cv::Point2f pts[4];
      rr.points(pts);
      std::vector<cv::Point> poly(pts, pts + 4);
      cv::fillConvexPoly(img, poly, cv::Scalar(120, 120, 140), cv::LINE_AA);
    }
    for (std::size_t i = 1; i < r.learned_path.size(); ++i) {
      cv::line(img, a.to_px(r.learned_path[i - 1].x(), r.learned_path[i - 1].y()),
               a.to_px(r.learned_path[i].x(), r.learned_path[i].y()), cv::Scalar(200, 80, 20), 2,
               cv::LINE_AA);
    }
    const TickSample* prev = nullptr;
    for (const auto& t : r.ticks) {
      const bool returning =
          t.returning || t.state == "RETURN" || t.state == "HOME_HOVER" || t.state == "HOLD";
      if (returning && prev != nullptr) {
        cv::line(img, a.to_px(prev->p.x(), prev->p.y()), a.to_px(t.p.x(), t.p.y()),
                 cv::Scalar(30, 30, 210), 2, cv::LINE_AA);
      }
      prev = returning ? &t : nullptr;
    }
    if (r.home) {
      cv::drawMarker(img, a.to_px(r.home->x(), r.home->y()), cv::Scalar(0, 140, 0), cv::MARKER_STAR,
                     18, 2);
    }
    cv::imwrite(dir + "/map.png", img);
  }
  write_line_plot(
      dir + "/cross_track.png", "Cross-track error along the return",
      "distance along the learned path [m]", "error [m]",
      {Series{xt.station_m, xt.error_m, 30, 30, 210, "y-z error to the learned path", true}});
  Series ok{{}, {}, 180, 110, 30, "localized", true};
  Series failed{{}, {}, 30, 30, 220, "failed", true};
  Series cam{{}, {}, 30, 30, 210, "camera", false};
  Series veh{{}, {}, 160, 160, 160, "vehicle heading", false};
  double along = 0.0;
  for (std::size_t i = 0; i < r.keyframes.size(); ++i) {
    const auto& k = r.keyframes[i];
    if (i > 0) {
      along += (k.p - r.keyframes[i - 1].p).norm();
    }
    (k.localized ? ok : failed).x.push_back(along);
    (k.localized ? ok : failed).y.push_back(k.inliers);
    cam.x.push_back(along);
    cam.y.push_back(k.camera_error_deg);
    veh.x.push_back(along);
    veh.y.push_back(k.vehicle_error_deg);
  }
  write_line_plot(dir + "/inliers.png", "Localization inliers per keyframe",
                  "distance flown on the return [m]", "inliers", {ok, failed});
  // Latency: the distributions of the snapshot's age at control and of capture to command.
  auto cdf = [](std::vector<double> v, unsigned char b, unsigned char g, unsigned char rr,
                const char* label) {
    std::sort(v.begin(), v.end());
    Series s{{}, {}, b, g, rr, label, false};
    for (std::size_t i = 0; i < v.size(); ++i) {
      s.x.push_back(v[i]);
      s.y.push_back(100.0 * static_cast<double>(i + 1) / static_cast<double>(v.size()));
    }
    return s;
  };
  write_line_plot(dir + "/latency.png", "Latency distributions (cumulative)", "milliseconds",
                  "% of samples",
                  {cdf(r.capture_to_command_ms, 30, 30, 210, "capture to command"),
                   cdf(r.snapshot_age_ms, 180, 110, 30, "snapshot age at control ticks"),
                   cdf(r.perception_frame_ms, 40, 150, 40, "perception per frame")});
  write_line_plot(dir + "/orientation_error.png", "Orientation error against the taught pose",
                  "distance flown on the return [m]", "error [deg]", {veh, cam});
}

}  // namespace homeward::hil

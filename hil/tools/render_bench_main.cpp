// homeward-render-bench: how many stereo pairs a second the bench's renderer makes on one core,
// flying a straight line over the village at a given altitude and camera pitch; optionally
// writes the first pair as PNG to look at.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "homeward/common/camera_mount.hpp"
#include "homeward/common/cli_checks.hpp"
#include "homeward/hil/stereo_renderer.hpp"
#include "homeward/hil/world.hpp"

namespace {

// A dataset is written only into a new or empty directory: an existing sequence's calib.txt,
// poses.txt and images are the user's, and this tool did not make them.
bool kitti_directory_usable(const std::string& kitti) {
  std::error_code ec;
  const bool exists = std::filesystem::exists(kitti, ec);
  if (!exists ||
      (std::filesystem::is_directory(kitti, ec) && std::filesystem::is_empty(kitti, ec))) {
    return true;
  }
  std::fprintf(
      stderr,
      "homeward-render-bench: --kitti %s: %s; the sequence is written only into a new or "
      "empty directory\n",
      kitti.c_str(),
      std::filesystem::is_directory(kitti, ec) ? "the directory is not empty" : "not a directory");
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Benchmark the HIL stereo renderer (one core)"};
  int frames = 150;
  double altitude = 12.0;
  double pitch_deg = 60.0;
  double speed = 7.0;
  std::string png;
  std::string kitti;
  uint32_t seed = 7;
  app.add_option("--frames", frames, "pairs to render")->check(CLI::Range(1, 1000000));
  app.add_option("--altitude", altitude, "metres above ground")
      ->check(homeward::finite_range(3.0, 60.0));
  app.add_option("--pitch", pitch_deg, "camera pitch below the horizon, degrees")
      ->check(homeward::finite_range(0.0, 90.0));
  app.add_option("--speed", speed, "m/s along the route")->check(homeward::finite_range(0.1, 20.0));
  app.add_option("--png", png, "write the first pair as PREFIX-left.png / -right.png");
  app.add_option("--seed", seed, "world seed");
  app.add_option("--kitti", kitti,
                 "also write the frames as a KITTI odometry sequence (images, calib.txt, "
                 "times.txt, poses.txt) to run homeward-replay on");
  CLI11_PARSE(app, argc, argv);
  if (!kitti.empty() && !kitti_directory_usable(kitti)) {
    return 2;
  }
  using namespace homeward;
  const std::vector<Eigen::Vector2d> route = {{0, 0}, {150, 0}, {150, 80}, {0, 80}, {0, 10}};
  const auto t_world0 = std::chrono::steady_clock::now();
  hil::World world(hil::WorldConfig{}, hil::Lighting{}, seed, route);
  const double world_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_world0).count();
  hil::CameraConfig camera;
  hil::StereoRenderer renderer(world, camera, seed);
  std::vector<uint8_t> left(static_cast<std::size_t>(camera.width) * camera.height);
  std::vector<uint8_t> right(left.size());
  const double dt = 1.0 / camera.rate_hz;
  std::vector<double> ms;
  if (!kitti.empty()) {
    std::filesystem::create_directories(kitti + "/image_0");
    std::filesystem::create_directories(kitti + "/image_1");
    std::ofstream calib(kitti + "/calib.txt");
    const double fx = camera.fx, cx = camera.principal_x(), cy = camera.principal_y();
    calib << "P0: " << fx << " 0 " << cx << " 0 0 " << camera.fy << " " << cy << " 0 0 0 1 0\n";
    calib << "P1: " << fx << " 0 " << cx << " " << -fx * camera.baseline_m << " 0 " << camera.fy
          << " " << cy << " 0 0 0 1 0\n";
  }
  std::ofstream times, poses;
  if (!kitti.empty()) {
    times.open(kitti + "/times.txt");
    poses.open(kitti + "/poses.txt");
  }
  Transform T_first;
  for (int i = 0; i < frames; ++i) {
    // Along the route at the given speed, the heading turning smoothly over 8 m at corners.
    const double s_along = 5.0 + speed * dt * i;
    auto at = [&](double s_m, Eigen::Vector2d& p, double& heading) {
      for (std::size_t k = 1; k < route.size(); ++k) {
        const Eigen::Vector2d seg = route[k] - route[k - 1];
        if (s_m <= seg.norm() || k + 1 == route.size()) {
          p = route[k - 1] + seg.normalized() * s_m;
          heading = std::atan2(seg.y(), seg.x());
          return;
        }
        s_m -= seg.norm();
      }
    };
    Eigen::Vector2d p, pa, pb;
    double h, ha, hb;
    at(s_along, p, h);
    at(std::max(0.0, s_along - 4.0), pa, ha);
    at(s_along + 4.0, pb, hb);
    const double heading = std::atan2(pb.y() - pa.y(), pb.x() - pa.x());
    const Eigen::Matrix3d C_world_vehicle = rotation_from_euler(0.0, 0.0, heading);
    const Eigen::Matrix3d C_vehicle_sensor =
        rotation_from_euler(0.0, pitch_deg * M_PI / 180.0, 0.0) * C_mount_sensor();
    const Transform T(C_world_vehicle * C_vehicle_sensor, Eigen::Vector3d(p.x(), p.y(), altitude));
    if (i == 0) {
      T_first = T;
    }
    const auto t0 = std::chrono::steady_clock::now();
    renderer.render_pair(T, T, dt, left.data(), right.data());
    ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    if (!kitti.empty()) {
      char name[32];
      std::snprintf(name, sizeof(name), "/%06d.png", i);
      cv::imwrite(kitti + "/image_0" + name,
                  cv::Mat(camera.height, camera.width, CV_8U, left.data()));
      cv::imwrite(kitti + "/image_1" + name,
                  cv::Mat(camera.height, camera.width, CV_8U, right.data()));
      times << dt * i << "\n";
      const Eigen::Matrix4d M = (T_first.inverse() * T).matrix();
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 4; ++c) {
          poses << M(r, c) << (r == 2 && c == 3 ? "\n" : " ");
        }
      }
    }
    if (i == 0 && !png.empty()) {
      cv::imwrite(png + "-left.png", cv::Mat(camera.height, camera.width, CV_8U, left.data()));
      cv::imwrite(png + "-right.png", cv::Mat(camera.height, camera.width, CV_8U, right.data()));
    }
  }
  std::sort(ms.begin(), ms.end());
  const double p50 = ms[ms.size() / 2];
  const double p99 = ms[std::min(ms.size() - 1, ms.size() * 99 / 100)];
  std::printf("world: %zu containers, ground %dx%d texels, generated in %.2f s\n",
              world.containers().size(), world.ground().width(), world.ground().height(), world_s);
  std::printf(
      "render %dx%d pairs at %.0f m, pitch %.0f deg: p50 %.2f ms, p99 %.2f ms per pair "
      "-> %.1f pairs/s on one core (target 30)\n",
      camera.width, camera.height, altitude, pitch_deg, p50, p99, 1000.0 / p50);
  return 0;
}

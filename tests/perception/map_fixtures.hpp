#pragma once
// Small maps on disk for the store's and the memory managers' tests: a chain of vertices 1 m
// apart with random landmarks, each vertex with 20 + id of them.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <random>
#include <string>

#include "homeward/perception/map_store.hpp"

namespace homeward::perception::map_fixtures {

inline StereoLandmarks landmarks(int n, int seed) {
  std::mt19937 rng(static_cast<uint32_t>(seed));
  std::uniform_real_distribution<double> u(-5, 5);
  StereoLandmarks lm;
  lm.descriptors = cv::Mat(n, 32, CV_8U);
  for (int i = 0; i < n; ++i) {
    lm.points.emplace_back(u(rng), u(rng), 10 + u(rng));
    lm.covariances.push_back(Eigen::Matrix3d::Identity() * 0.01 * (i + 1));
    lm.left_px.emplace_back(100 + i, 50 + i);
    lm.right_u.push_back(90 + i);
    lm.octave.push_back(i % 3);
    for (int k = 0; k < 32; ++k) lm.descriptors.at<uint8_t>(i, k) = static_cast<uint8_t>(rng());
  }
  return lm;
}

inline std::string fresh_dir(const std::string& name) {
  const std::string dir =
      ::testing::TempDir() + "homeward_map_" + name + "_" + std::to_string(getpid());
  std::filesystem::remove_all(dir);
  return dir;
}

// Writes a chain of n vertices with edges 1 m apart.
inline void write_chain(const std::string& dir, int n) {
  MapStore store(dir);
  for (int i = 0; i < n; ++i) {
    Vertex v;
    v.id = static_cast<uint64_t>(i);
    v.t_ns = i * 100;
    v.T_sensor_vehicle = Transform::exp((Vector6d() << 0.1, 0, 0, 0, 0.2, 0).finished());
    store.append_vertex(v, landmarks(20 + i, i));
    if (i > 0) {
      Edge e;
      e.from = static_cast<uint64_t>(i - 1);
      e.to = static_cast<uint64_t>(i);
      e.T_to_from = Transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-1.0, 0, 0));
      e.covariance = Matrix6d::Identity() * 0.001;
      store.append_edge(e);
    }
  }
}

}  // namespace homeward::perception::map_fixtures

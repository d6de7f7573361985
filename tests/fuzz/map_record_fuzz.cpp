// libFuzzer target: arbitrary bytes as a map segment (graph-0000.log) through MapStore::load
// and the landmark reader, as a damaged or hostile map on disk would reach them. Nothing may
// crash or read out of bounds (AddressSanitizer, UBSan), and nothing impossible may be loaded
// silently: every vertex and edge that load() accepts has finite numbers and a unit quaternion.

#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "homeward/perception/map_store.hpp"

using namespace homeward::perception;

namespace {

const std::string& dir() {
  static const std::string d = [] {
    std::string t = "/tmp/homeward-map-fuzz-" + std::to_string(getpid());
    std::filesystem::create_directories(t);
    return t;
  }();
  return d;
}

bool finite(const homeward::Transform& T) {
  return T.matrix().allFinite() &&
         std::abs(T.C().determinant() - 1.0) < 1e-6;  // a rotation, not a NaN or a shear
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  {
    std::ofstream out(MapStore::segment_name(dir(), 0), std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  PoseGraph graph;
  MapStore::load(dir(), graph, true);
  for (const auto& [id, v] : graph.vertices()) {
    if (!finite(v.T_sensor_vehicle) || (v.T_local_vehicle && !finite(*v.T_local_vehicle))) {
      std::abort();
    }
    if (v.landmarks) {
      for (std::size_t i = 0; i < v.landmarks->size(); ++i) {
        if (!v.landmarks->points[i].allFinite() || !v.landmarks->covariances[i].allFinite()) {
          std::abort();
        }
      }
    }
  }
  for (const auto& e : graph.edges()) {
    if (!finite(e.T_to_from) || !e.covariance.allFinite()) {
      std::abort();
    }
  }
  return 0;
}

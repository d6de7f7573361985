// ceres_reference.hpp in a build without Ceres: the configuration refuses solver: ceres there
// (ceres_available() is false), so reaching these is a programming error.

#include <stdexcept>

#include "homeward/perception/ceres_reference.hpp"

namespace homeward::perception {

namespace {

[[noreturn]] void unavailable() {
  throw std::logic_error(
      "this homeward was built without Ceres (install libceres-dev and rebuild)");
}

}  // namespace

bool ceres_available() { return false; }

BundleSummary solve_bundle_adjustment_ceres(BundleProblem&, const StereoCamera&,
                                            const BundleOptions&) {
  unavailable();
}

Eigen::MatrixXd bundle_pose_covariance_ceres(const BundleProblem&, const StereoCamera&, double) {
  unavailable();
}

RefineResult refine_pose_ceres(const Transform&, const std::vector<StereoObservation>&,
                               const StereoCamera&, const RefineConfig&, bool) {
  unavailable();
}

}  // namespace homeward::perception

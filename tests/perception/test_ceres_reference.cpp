// The hand-written estimators held to Ceres (ceres_reference.hpp), which shares none of their
// Jacobians: on the same problems, run to convergence, both must stop at the same minimum (the
// costs to a relative 1e-6, the poses to 1e-5 m and 1e-6 rad) with the same covariance. If
// they do not, a user of the refined map gets the hand-written solver's mistake: a wrong
// Jacobian moves the point where Levenberg-Marquardt stops, not just how fast it gets there.
// The problems: random windows, well posed and ill-conditioned (far landmarks, left-only
// observations, a step held by its prior alone, a fifth of the matches wrong), the windows the
// flying pipeline builds from the bench's rendered flight, and from the shared KITTI sequence
// where it is present; for the pose refiner, random problems and the real steps between those
// keyframes.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

#include "../drivers/shared_data.hpp"
#include "homeward/camera/frame_from_source.hpp"
#include "homeward/common/config.hpp"
#include "homeward/drivers/camera/kitti_source.hpp"
#include "homeward/perception/bundle_adjustment.hpp"
#include "homeward/perception/ceres_reference.hpp"
#include "homeward/perception/pose_refiner.hpp"
#include "homeward/perception/visual_odometry.hpp"
#include "homeward/perception/windowed_refinement.hpp"
#include "rendered_sequence.hpp"

namespace homeward::perception {
namespace {

const StereoCamera kCal{350.0, 350.0, 335.5, 187.5, 0.12, 672, 376};

#define SKIP_WITHOUT_CERES()                                                         \
  if (!ceres_available()) {                                                          \
    GTEST_SKIP() << "skipped: this build has no Ceres (libceres-dev not installed)"; \
  }

// The agreement the issue asks of the two solvers at convergence.
constexpr double kCostTolerance = 1e-6;         // relative
constexpr double kTranslationTolerance = 1e-5;  // m
constexpr double kRotationTolerance = 1e-6;     // rad
constexpr double kCovarianceTolerance = 1e-6;   // relative, Frobenius

BundleOptions converged() {
  BundleOptions o;
  o.max_iterations = 500;
  o.function_tolerance = 1e-15;
  return o;
}

struct WindowSpec {
  int poses = 6;
  int points = 150;
  double noise_px = 0.5;
  double depth_min_m = 4.0, depth_max_m = 12.0;
  double outlier_share = 0.0;  // observations replaced by a wrong match
  double left_only_share = 0.0;
  int prior_only_pose = -1;  // a pose without observations, held by priors on both sides
};

StereoMeasurement measure(const Eigen::Vector3d& p, double noise_px, bool right,
                          std::normal_distribution<double>& px, std::mt19937& rng) {
  StereoMeasurement m;
  m.u = kCal.fx * p.x() / p.z() + kCal.cx + noise_px * px(rng);
  m.v = kCal.fy * p.y() / p.z() + kCal.cy + noise_px * px(rng);
  m.u_right = kCal.fx * (p.x() - kCal.baseline_m) / p.z() + kCal.cx + noise_px * px(rng);
  m.sigma_px = 0.7;
  m.has_right = right;
  return m;
}

void add_priors(const WindowSpec& spec, const std::vector<Transform>& truth, BundleProblem& b,
                std::mt19937& rng) {
  std::normal_distribution<double> n01(0.0, 1.0);
  for (int k : {spec.prior_only_pose, spec.prior_only_pose + 1}) {
    if (k < 1 || k >= spec.poses) {
      continue;
    }
    const Transform T_b_a =
        truth[static_cast<std::size_t>(k)] * truth[static_cast<std::size_t>(k - 1)].inverse();
    const Vector6d noise = (Vector6d() << 0.02 * n01(rng), 0.02 * n01(rng), 0.02 * n01(rng),
                            0.005 * n01(rng), 0.005 * n01(rng), 0.005 * n01(rng))
                               .finished();
    b.priors.push_back({k - 1, k, Transform::exp(noise) * T_b_a, 0.03, 0.01});
  }
}

// A camera moving 0.5 m forward per pose and turning slightly; the state perturbed from the
// truth by about 3 cm and 1 degree per pose and 5 cm per landmark.
BundleProblem random_window(const WindowSpec& spec, std::mt19937& rng) {
  std::uniform_real_distribution<double> xy(-4.0, 4.0), depth(spec.depth_min_m, spec.depth_max_m),
      unit(0.0, 1.0), image(0.0, 600.0);
  std::normal_distribution<double> px(0.0, 1.0), n01(0.0, 1.0);
  std::vector<Transform> truth;
  BundleProblem b;
  for (int k = 0; k < spec.poses; ++k) {
    truth.push_back(Transform::exp((Vector6d() << 0, 0, -0.5 * k, 0, 0.01 * k, 0).finished()));
    const Vector6d d = (Vector6d() << 0.03 * n01(rng), 0.03 * n01(rng), 0.03 * n01(rng),
                        0.017 * n01(rng), 0.017 * n01(rng), 0.017 * n01(rng))
                           .finished();
    b.T_k_0.push_back(k == 0 ? truth[0] : Transform::exp(d) * truth.back());
  }
  for (int j = 0; j < spec.points; ++j) {
    const Eigen::Vector3d p(xy(rng) * depth(rng) / 8.0, xy(rng) * 0.5, depth(rng));
    b.points.push_back(p + 0.05 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng)));
    for (int k = 0; k < spec.poses; ++k) {
      if (k == spec.prior_only_pose) {
        continue;
      }
      StereoMeasurement m = measure(truth[static_cast<std::size_t>(k)] * p, spec.noise_px,
                                    unit(rng) >= spec.left_only_share, px, rng);
      if (unit(rng) < spec.outlier_share) {
        m.u = image(rng);
        m.v = image(rng) * 0.6;
        m.u_right = m.u - 5.0;
      }
      b.observations.push_back({k, j, m});
    }
  }
  add_priors(spec, truth, b, rng);
  return b;
}

// The difference of two poses (m, rad), checked against the tolerances.
std::pair<double, double> expect_same_pose(const Transform& a, const Transform& b,
                                           const std::string& what) {
  const Transform d = a * b.inverse();
  EXPECT_LT(d.r().norm(), kTranslationTolerance) << what;
  EXPECT_LT(d.rotation_angle(), kRotationTolerance) << what;
  return {d.r().norm(), d.rotation_angle()};
}

// Both solvers from the same start to convergence; returns their solutions for more checks.
std::pair<BundleProblem, BundleProblem> expect_same_minimum(const BundleProblem& start,
                                                            const StereoCamera& cal,
                                                            const std::string& what) {
  BundleProblem schur = start, ceres = start;
  const BundleSummary s = solve_bundle_adjustment_schur(schur, cal, converged());
  const BundleSummary c = solve_bundle_adjustment_ceres(ceres, cal, converged());
  EXPECT_TRUE(s.usable && c.usable) << what;
  EXPECT_NEAR(s.initial_cost, c.initial_cost, 1e-9 * c.initial_cost)
      << what << ": the two define the same cost";
  EXPECT_NEAR(s.final_cost, c.final_cost, kCostTolerance * c.final_cost) << what;
  EXPECT_NEAR(bundle_cost(ceres, cal, 2.0), c.final_cost, 1e-9 * c.final_cost) << what;
  double worst_m = 0.0, worst_rad = 0.0;
  for (std::size_t k = 0; k < start.T_k_0.size(); ++k) {
    const auto [m, rad] =
        expect_same_pose(schur.T_k_0[k], ceres.T_k_0[k], what + ", pose " + std::to_string(k));
    worst_m = std::max(worst_m, m);
    worst_rad = std::max(worst_rad, rad);
  }
  std::printf(
      "%s: %zu poses, %zu observations; Schur %d iterations, Ceres %d; cost %.6f and %.6f; "
      "poses apart by at most %.1e m, %.1e rad\n",
      what.c_str(), start.T_k_0.size(), start.observations.size(), s.iterations, c.iterations,
      s.final_cost, c.final_cost, worst_m, worst_rad);
  return {schur, ceres};
}

void expect_same_covariance(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                            const std::string& what) {
  ASSERT_GT(a.size(), 0) << what << ": the Schur-derived covariance";
  ASSERT_EQ(a.rows(), b.rows()) << what << ": Ceres's covariance";
  EXPECT_LT((a - b).norm(), kCovarianceTolerance * b.norm()) << what;
}

// The same minimum, and there the same covariance of the poses: the inverse of the reduced
// camera system against ceres::Covariance.
void expect_same_solution(const BundleProblem& start, const std::string& what) {
  const auto [schur, ceres] = expect_same_minimum(start, kCal, what);
  expect_same_covariance(bundle_pose_covariance(schur, kCal, 2.0),
                         bundle_pose_covariance_ceres(ceres, kCal, 2.0), what);
}

TEST(CeresReference, WellPosedWindowsStopAtCeresMinimumWithItsCovariance) {
  SKIP_WITHOUT_CERES();
  std::mt19937 rng(11);
  for (int trial = 0; trial < 4; ++trial) {
    WindowSpec spec;
    spec.poses = 4 + 2 * trial;
    spec.outlier_share = 0.05;
    const std::string what = "random window " + std::to_string(trial);
    expect_same_solution(random_window(spec, rng), what);
  }
}

TEST(CeresReference, IllConditionedWindowsStopAtCeresMinimum) {
  SKIP_WITHOUT_CERES();
  std::mt19937 rng(12);
  WindowSpec far;  // 20-80 m away on a 12 cm baseline: 0.5-2 px of disparity
  far.depth_min_m = 20.0;
  far.depth_max_m = 80.0;
  WindowSpec left_only;  // half the observations without a right match
  left_only.left_only_share = 0.5;
  WindowSpec prior_held;  // pose 3 seen by nothing: only the priors on its two steps hold it
  prior_held.poses = 7;
  prior_held.prior_only_pose = 3;
  WindowSpec mismatched;  // a fifth of the matches wrong: the Cauchy loss's concave part
  mismatched.outlier_share = 0.2;
  const std::vector<std::pair<std::string, WindowSpec>> cases{
      {"far landmarks", far},
      {"left-only observations", left_only},
      {"a pose held by its priors", prior_held},
      {"a fifth mismatched", mismatched}};
  for (const auto& [what, spec] : cases) {
    expect_same_solution(random_window(spec, rng), what);
  }
}

TEST(CeresReference, BothRefuseAMalformedWindow) {
  SKIP_WITHOUT_CERES();
  std::mt19937 rng(13);
  BundleProblem b = random_window(WindowSpec{}, rng);
  b.observations.back().point = static_cast<int>(b.points.size());
  BundleProblem c = b;
  EXPECT_FALSE(solve_bundle_adjustment_schur(b, kCal, converged()).usable);
  EXPECT_FALSE(solve_bundle_adjustment_ceres(c, kCal, converged()).usable);
  EXPECT_EQ(bundle_pose_covariance(b, kCal, 2.0).size(), 0);
}

// The flying pipeline's windows: VisualOdometry's keyframes over a sequence, made into windows
// of eight keyframes (every fourth keyframe ends one) and into BundleProblems by window_problem,
// exactly what WindowedRefiner hands its solver.
struct PipelineRun {
  std::vector<WindowKeyframe> keyframes;
  std::vector<BundleProblem> windows;
  StereoCamera calibration;
};

template <class NextFrame>
PipelineRun run_pipeline(NextFrame next_frame, std::size_t most_windows) {
  VisualOdometry vo{VoConfig{}};
  auto frame = std::make_unique<ipc::StereoFrame>();
  PipelineRun run;
  while (run.windows.size() < most_windows && next_frame(*frame)) {
    if (!vo.process(*frame).new_keyframe) {
      continue;
    }
    run.calibration = ipc::stereo_camera(*frame);
    const Keyframe& kf = vo.keyframe();
    run.keyframes.push_back(WindowKeyframe{kf.id, std::make_shared<StereoLandmarks>(kf.landmarks),
                                           kf.matches_to_previous, vo.last_keyframe_edge(),
                                           vo.last_keyframe_edge_covariance()});
    if (run.keyframes.size() >= 8 && run.keyframes.size() % 4 == 0) {
      const std::vector<WindowKeyframe> window(run.keyframes.end() - 8, run.keyframes.end());
      run.windows.push_back(window_problem(window, WindowConfig{}));
    }
  }
  return run;
}

// The pose refiner's problem on a real step between two keyframes: the previous keyframe's
// stereo landmarks against where VO matched them in this one, from VO's estimate.
std::vector<StereoObservation> step_observations(const WindowKeyframe& previous,
                                                 const WindowKeyframe& current) {
  std::vector<StereoObservation> obs;
  for (const auto& [i_prev, i_this] : current.matches_to_previous) {
    const auto p = static_cast<std::size_t>(i_prev), c = static_cast<std::size_t>(i_this);
    const StereoLandmarks& lm = *current.landmarks;
    obs.push_back(StereoObservation{previous.landmarks->points[p], lm.left_px[c].x(),
                                    lm.left_px[c].y(), lm.right_u[c],
                                    0.7 * std::pow(1.2, lm.octave[c]), lm.stereo(c)});
  }
  return obs;
}

void expect_same_refined_pose(const Transform& start, const std::vector<StereoObservation>& obs,
                              const StereoCamera& cal, const std::string& what);

void expect_pipeline_agrees(const PipelineRun& run, const std::string& what) {
  for (std::size_t i = 0; i < run.windows.size(); ++i) {
    EXPECT_GT(run.windows[i].observations.size(), 200u);
    expect_same_minimum(run.windows[i], run.calibration, what + " window " + std::to_string(i));
  }
  for (std::size_t k = 1; k < std::min<std::size_t>(run.keyframes.size(), 6); ++k) {
    expect_same_refined_pose(run.keyframes[k].T_this_previous,
                             step_observations(run.keyframes[k - 1], run.keyframes[k]),
                             run.calibration, what + " step " + std::to_string(k));
  }
}

TEST(CeresReference, TheRenderedFlightsWindowsAndStepsStopAtCeresMinimum) {
  SKIP_WITHOUT_CERES();
  // 3 m/s at the renderer's 10 Hz, turning 3 degrees a frame: keyframes every few frames.
  test::RenderedSequence sequence(60, 0.3, 0.05);
  int k = 0;
  const PipelineRun run = run_pipeline(
      [&](ipc::StereoFrame& f) {
        if (k >= sequence.size()) {
          return false;
        }
        sequence.render(k++, f);
        return true;
      },
      2);
  ASSERT_FALSE(run.windows.empty()) << "the rendered flight made fewer than 8 keyframes";
  expect_pipeline_agrees(run, "rendered");
}

TEST(CeresReference, TheSharedKittiWindowsAndStepsStopAtCeresMinimum) {
  SKIP_WITHOUT_CERES();
  if (!test::have_kitti_seq1()) {
    GTEST_SKIP() << "skipped: no shared data at " << test::kitti_seq1_dir();
  }
  drivers::KittiSource source(test::kitti_seq1_dir(), {});
  const PipelineRun run =
      run_pipeline([&](ipc::StereoFrame& f) { return camera::read_frame(source, f); }, 3);
  ASSERT_EQ(run.windows.size(), 3u);
  expect_pipeline_agrees(run, "KITTI");
}

// Landmarks 4-30 m ahead seen from T_cur_ref, with noise, a share of gross outliers and a share
// without a right match.
std::vector<StereoObservation> random_observations(const Transform& T_cur_ref, double outliers,
                                                   double left_only, std::mt19937& rng) {
  std::uniform_real_distribution<double> xy(-6.0, 6.0), depth(4.0, 30.0), unit(0.0, 1.0),
      bad(-30.0, 30.0);
  std::normal_distribution<double> px(0.0, 1.0);
  std::vector<StereoObservation> obs;
  for (int i = 0; i < 150; ++i) {
    const Eigen::Vector3d p_ref(xy(rng), xy(rng), depth(rng));
    const StereoMeasurement m = measure(T_cur_ref * p_ref, 0.5, unit(rng) >= left_only, px, rng);
    StereoObservation o{p_ref, m.u, m.v, m.u_right, m.sigma_px, m.has_right};
    if (unit(rng) < outliers) {
      o.u += bad(rng);
      o.v += bad(rng);
    }
    obs.push_back(o);
  }
  return obs;
}

// Both refiners from the same start to convergence: the same pose, cost, inliers and
// covariance.
void expect_same_refined_pose(const Transform& start, const std::vector<StereoObservation>& obs,
                              const StereoCamera& cal, const std::string& what) {
  RefineConfig config;
  config.max_iterations = 200;
  config.function_tolerance = 1e-15;
  const RefineResult a = refine_pose_analytic(start, obs, cal, config);
  const RefineResult c = refine_pose_ceres(start, obs, cal, config, true);
  ASSERT_TRUE(a.ok && c.ok) << what;
  EXPECT_NEAR(a.final_cost, c.final_cost, kCostTolerance * c.final_cost) << what;
  const auto [m, rad] = expect_same_pose(a.T_cur_ref, c.T_cur_ref, what);
  EXPECT_EQ(a.inliers, c.inliers) << what;
  expect_same_covariance(a.covariance, c.covariance, what);
  std::printf("%s: %zu observations; cost %.6f and %.6f; poses apart by %.1e m, %.1e rad\n",
              what.c_str(), obs.size(), a.final_cost, c.final_cost, m, rad);
}

TEST(CeresReference, ThePoseRefinerStopsAtCeresMinimumWithItsCovariance) {
  SKIP_WITHOUT_CERES();
  std::mt19937 rng(14);
  const Transform T_cur_ref =
      Transform::exp((Vector6d() << 0.1, -0.05, -1.2, 0.02, -0.04, 0.01).finished());
  const Transform start =
      Transform::exp((Vector6d() << 0.15, 0.1, -0.2, 0.03, 0.02, -0.03).finished()) * T_cur_ref;
  const std::vector<std::pair<double, double>> shares{{0.0, 0.0}, {0.1, 0.0}, {0.2, 0.5}};
  for (const auto& [outliers, left_only] : shares) {
    const std::string what = "refiner, outliers " + std::to_string(outliers) + ", left only " +
                             std::to_string(left_only);
    expect_same_refined_pose(start, random_observations(T_cur_ref, outliers, left_only, rng), kCal,
                             what);
  }
}

TEST(CeresReference, TheSolverIsChosenInTheConfigurationAndRefusedWhereAbsent) {
  const auto node = ConfigNode::parse(
      "refinement: {solver: ceres}\nvo: {refine: {solver: ceres}}\n", "test.yaml");
  WindowConfig window;
  RefineConfig refine;
  window.read(node.section("refinement"));
  refine.read(node.section("vo").section("refine"));
  EXPECT_EQ(window.solver, "ceres");
  EXPECT_EQ(refine.solver, "ceres");
  if (ceres_available()) {
    EXPECT_NO_THROW(window.validate(node.section("refinement")));
    EXPECT_NO_THROW(refine.validate(node.section("vo").section("refine")));
  } else {
    EXPECT_THROW(window.validate(node.section("refinement")), ConfigError);
  }
  const auto typo = ConfigNode::parse("solver: schurr\n", "test.yaml");
  WindowConfig misspelt;
  misspelt.read(typo);
  EXPECT_THROW(misspelt.validate(typo), ConfigError);
}

}  // namespace
}  // namespace homeward::perception

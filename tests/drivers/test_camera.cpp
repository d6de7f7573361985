// Camera sources: the two KITTI layouts (on the real shared frames where present), EuRoC with
// its rectification, frame ranges, and clear errors.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <random>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "homeward/drivers/camera/euroc_source.hpp"
#include "homeward/drivers/camera/kitti_source.hpp"
#include "homeward/drivers/camera/stereo_source.hpp"
#include "shared_data.hpp"

namespace homeward {
namespace {

using namespace drivers;
namespace fs = std::filesystem;

std::unique_ptr<ipc::StereoFrame> new_frame() { return std::make_unique<ipc::StereoFrame>(); }

TEST(FrameRange, ParsesAndRejects) {
  auto r = parse_frame_range("10:20:3");
  EXPECT_TRUE(r.contains(10));
  EXPECT_TRUE(r.contains(13));
  EXPECT_FALSE(r.contains(12));
  EXPECT_FALSE(r.contains(20));
  r = parse_frame_range(":5");
  EXPECT_TRUE(r.contains(0));
  EXPECT_FALSE(r.contains(5));
  r = parse_frame_range("3:");
  EXPECT_TRUE(r.contains(1000000));
  EXPECT_THROW(parse_frame_range("5"), std::invalid_argument);
  EXPECT_THROW(parse_frame_range("5:2"), std::invalid_argument);
  EXPECT_THROW(parse_frame_range("0:10:0"), std::invalid_argument);
  EXPECT_THROW(parse_frame_range("a:b"), std::invalid_argument);
}

TEST(KittiSource, ReadsTheSharedSequence) {
  if (!test::have_kitti_seq1()) {
    GTEST_SKIP() << "skipped: no shared data at " << test::kitti_seq1_dir();
  }
  KittiSource source(test::kitti_seq1_dir(), {});
  EXPECT_EQ(source.remaining(), 51);
  auto f = new_frame();
  ASSERT_TRUE(source.next(*f));
  EXPECT_EQ(f->width, 1226);
  EXPECT_EQ(f->height, 370);
  EXPECT_DOUBLE_EQ(f->calibration.fx, 707.0912);
  EXPECT_DOUBLE_EQ(f->calibration.cx, 601.8873);
  EXPECT_DOUBLE_EQ(f->calibration.cy, 183.1104);
  EXPECT_NEAR(f->calibration.baseline_m, 0.5371, 1e-4);
  EXPECT_EQ(f->t_ns, 0);
  ASSERT_TRUE(source.next(*f));
  EXPECT_EQ(f->t_ns, 100'000'000) << "no times.txt: 10 Hz from t = 0";
  EXPECT_DOUBLE_EQ(source.rate_hz(), 10.0);
}

TEST(KittiSource, FrameRangeKeepsOriginalTimesAndResizeScalesTheCalibration) {
  if (!test::have_kitti_seq1()) {
    GTEST_SKIP() << "skipped: no shared data at " << test::kitti_seq1_dir();
  }
  SourceOptions options;
  options.frames = parse_frame_range("1:51:2");
  options.width = 672;
  options.height = 376;
  KittiSource source(test::kitti_seq1_dir(), options);
  EXPECT_EQ(source.remaining(), 25);
  auto f = new_frame();
  int n = 0;
  int64_t last_t = 0;
  while (source.next(*f)) {
    last_t = f->t_ns;
    ++n;
  }
  EXPECT_EQ(n, 25);
  EXPECT_EQ(last_t, 4'900'000'000) << "frame 49 at 4.9 s";
  EXPECT_EQ(f->width, 672);
  EXPECT_NEAR(f->calibration.fx, 707.0912 * 672.0 / 1226.0, 1e-9);
  EXPECT_NEAR(f->calibration.fy, 707.0912 * 376.0 / 370.0, 1e-9);
  EXPECT_NEAR(f->calibration.baseline_m, 0.5371, 1e-4) << "resizing keeps the baseline";
}

void write_random_png(const fs::path& path, int w, int h, int seed) {
  cv::Mat img(h, w, CV_8UC1);
  cv::RNG rng(static_cast<uint64_t>(seed));
  rng.fill(img, cv::RNG::UNIFORM, 0, 255);
  cv::imwrite(path.string(), img);
}

TEST(KittiSource, ReadsTheOfficialLayoutWithLabelsAndTimes) {
  const fs::path dir = fs::path(::testing::TempDir()) / "homeward_kitti_official";
  fs::remove_all(dir);
  fs::create_directories(dir / "image_0");
  fs::create_directories(dir / "image_1");
  for (int i = 0; i < 3; ++i) {
    char name[16];
    std::snprintf(name, sizeof(name), "%06d.png", i);
    write_random_png(dir / "image_0" / name, 64, 48, i);
    write_random_png(dir / "image_1" / name, 64, 48, i + 10);
  }
  std::ofstream(dir / "calib.txt") << "P0: 100 0 32 0 0 100 24 0 0 0 1 0\n"
                                      "P1: 100 0 32 -50 0 100 24 0 0 0 1 0\n"
                                      "P2: 1 0 0 0 0 1 0 0 0 0 1 0\n";
  std::ofstream(dir / "times.txt") << "0.0\n0.103\n0.207\n";
  KittiSource source(dir.string(), {});
  auto f = new_frame();
  ASSERT_TRUE(source.next(*f));
  ASSERT_TRUE(source.next(*f));
  EXPECT_EQ(f->t_ns, 103'000'000);
  EXPECT_DOUBLE_EQ(f->calibration.baseline_m, 0.5);
  EXPECT_EQ(f->width, 64);
}

TEST(KittiSource, MissingCalibrationNamesTheFile) {
  const fs::path dir = fs::path(::testing::TempDir()) / "homeward_kitti_nocalib";
  fs::remove_all(dir);
  fs::create_directories(dir / "image_l");
  fs::create_directories(dir / "image_r");
  write_random_png(dir / "image_l" / "000000.png", 8, 8, 1);
  write_random_png(dir / "image_r" / "000000.png", 8, 8, 2);
  try {
    KittiSource source(dir.string(), {});
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("calib.txt"), std::string::npos) << e.what();
  }
  EXPECT_THROW(open_stereo_source("kitti:/nonexistent/homeward"), std::runtime_error);
  EXPECT_THROW(open_stereo_source("zed:/dev/video0"), std::runtime_error);
}

void write_euroc_camera(const fs::path& dir, const std::string& t_bs, int seed) {
  fs::create_directories(dir / "data");
  std::ofstream yaml(dir / "sensor.yaml");
  yaml << "%YAML:1.0\nsensor_type: camera\ncomment: synthetic\n"
       << "T_BS:\n  cols: 4\n  rows: 4\n  data: [" << t_bs << "]\n"
       << "rate_hz: 20\nresolution: [160, 120]\ncamera_model: pinhole\n"
       << "intrinsics: [100.0, 100.0, 79.5, 59.5]\n"
       << "distortion_model: radial-tangential\n"
       << "distortion_coefficients: [0.0, 0.0, 0.0, 0.0]\n";
  std::ofstream csv(dir / "data.csv");
  csv << "#timestamp [ns],filename\n";
  for (int i = 0; i < 3; ++i) {
    const std::string name = std::to_string(1403636579763555584LL + i * 50000000LL) + ".png";
    csv << 1403636579763555584LL + i * 50000000LL << "," << name << "\n";
    write_random_png(dir / "data" / name, 160, 120, seed + i);
  }
}

TEST(EurocSource, RectifiesWithTheCalibrationOfItsSensorYaml) {
  const fs::path dir = fs::path(::testing::TempDir()) / "homeward_euroc";
  fs::remove_all(dir);
  write_euroc_camera(dir / "mav0" / "cam0", "1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1", 1);
  write_euroc_camera(dir / "mav0" / "cam1", "1,0,0,0.11, 0,1,0,0, 0,0,1,0, 0,0,0,1", 7);
  EurocSource source(dir.string(), {});
  EXPECT_EQ(source.remaining(), 3);
  auto f = new_frame();
  ASSERT_TRUE(source.next(*f));
  EXPECT_EQ(f->width, 160);
  EXPECT_EQ(f->t_ns, 1403636579763555584LL);
  EXPECT_NEAR(f->calibration.baseline_m, 0.11, 1e-9);
  EXPECT_NEAR(f->calibration.fx, 100.0, 1.0);
  // Ideal, already aligned cameras: rectification leaves the image (nearly) as it was.
  const cv::Mat original =
      cv::imread((dir / "mav0/cam0/data/1403636579763555584.png").string(), cv::IMREAD_GRAYSCALE);
  const cv::Mat rectified(120, 160, CV_8UC1, f->left);
  EXPECT_LT(cv::norm(original, rectified, cv::NORM_L1) / (160.0 * 120.0), 2.0);
}

TEST(V4l2Source, MissingDeviceIsAClearError) {
  try {
    open_stereo_source("v4l2:/dev/homeward-no-video:672x376");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/homeward-no-video"), std::string::npos);
  }
}

}  // namespace
}  // namespace homeward

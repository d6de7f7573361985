// Camera sources: the two KITTI layouts (on the real shared frames where present), EuRoC as
// distributed with its rectification, the ZED's and OpenCV's calibration files, frame ranges,
// and clear errors.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <random>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "homeward/camera/frame_from_source.hpp"
#include "homeward/drivers/camera/calibration_file.hpp"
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
  ASSERT_TRUE(camera::read_frame(source, *f));
  EXPECT_EQ(f->width, 1226);
  EXPECT_EQ(f->height, 370);
  EXPECT_DOUBLE_EQ(f->calibration.fx, 707.0912);
  EXPECT_DOUBLE_EQ(f->calibration.cx, 601.8873);
  EXPECT_DOUBLE_EQ(f->calibration.cy, 183.1104);
  EXPECT_NEAR(f->calibration.baseline_m, 0.5371, 1e-4);
  EXPECT_EQ(f->t_ns, 0);
  ASSERT_TRUE(camera::read_frame(source, *f));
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
  while (camera::read_frame(source, *f)) {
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

// The official KITTI layout in a fresh temporary directory: `frames` random 64x48 pairs in
// image_0/ and image_1/ (calib.txt and times.txt are the caller's).
fs::path write_kitti_images(const std::string& name, int frames) {
  const fs::path dir = fs::path(::testing::TempDir()) / name;
  fs::remove_all(dir);
  fs::create_directories(dir / "image_0");
  fs::create_directories(dir / "image_1");
  for (int i = 0; i < frames; ++i) {
    char file[16];
    std::snprintf(file, sizeof(file), "%06d.png", i);
    write_random_png(dir / "image_0" / file, 64, 48, i);
    write_random_png(dir / "image_1" / file, 64, 48, i + 10);
  }
  return dir;
}

TEST(KittiSource, ReadsTheOfficialLayoutWithLabelsAndTimes) {
  const fs::path dir = write_kitti_images("homeward_kitti_official", 3);
  std::ofstream(dir / "calib.txt") << "P0: 100 0 32 0 0 100 24 0 0 0 1 0\n"
                                      "P1: 100 0 32 -50 0 100 24 0 0 0 1 0\n"
                                      "P2: 1 0 0 0 0 1 0 0 0 0 1 0\n";
  std::ofstream(dir / "times.txt") << "0.0\n0.103\n0.207\n";
  KittiSource source(dir.string(), {});
  auto f = new_frame();
  ASSERT_TRUE(camera::read_frame(source, *f));
  ASSERT_TRUE(camera::read_frame(source, *f));
  EXPECT_EQ(f->t_ns, 103'000'000);
  EXPECT_DOUBLE_EQ(f->calibration.baseline_m, 0.5);
  EXPECT_EQ(f->width, 64);
}

// The sources' own contract, without the message layer: the pair goes into the caller's two
// buffers, and the capture says its size, time and model; a buffer too small for the pair is
// an error naming both sizes, with nothing written past the buffer.
TEST(KittiSource, WritesIntoPlainBuffersAndRefusesOnesTooSmall) {
  const fs::path dir = write_kitti_images("homeward_kitti_buffers", 2);
  std::ofstream(dir / "calib.txt") << "P0: 100 0 31.5 0 0 100 23.5 0 0 0 1 0\n"
                                      "P1: 100 0 31.5 -50 0 100 23.5 0 0 0 1 0\n";
  std::ofstream(dir / "times.txt") << "0.0\n0.1\n";
  KittiSource source(dir.string(), {});
  std::vector<uint8_t> left(64 * 48 + 1, 0xAA), right(64 * 48 + 1, 0xAA);
  StereoCapture capture;
  ASSERT_TRUE(source.next(StereoImageBuffer{left.data(), right.data(), 64, 48}, capture));
  EXPECT_EQ(capture.width, 64);
  EXPECT_EQ(capture.height, 48);
  EXPECT_EQ(capture.camera.width, 64);
  EXPECT_EQ(capture.camera.height, 48);
  EXPECT_DOUBLE_EQ(capture.camera.fx, 100.0);
  EXPECT_DOUBLE_EQ(capture.camera.baseline_m, 0.5);
  EXPECT_EQ(left.back(), 0xAA) << "written past the buffer";
  EXPECT_EQ(
      cv::countNonZero(cv::Mat(48, 64, CV_8UC1, left.data()) !=
                       cv::imread((dir / "image_0" / "000000.png").string(), cv::IMREAD_GRAYSCALE)),
      0)
      << "the left buffer does not hold the first left image";
  EXPECT_FALSE(source.next(StereoImageBuffer{left.data(), right.data(), 32, 48}, capture));
  EXPECT_NE(source.error().find("64x48 is larger than the buffer given (32x48)"), std::string::npos)
      << source.error();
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

// sensor.yaml and data.csv exactly as ETH distributes EuRoC MAV: no OpenCV directive, comments,
// T_BS data over several lines, and data.csv with CRLF line ends.
void write_euroc_camera(const fs::path& dir, const std::string& t_bs, int seed, int images = 3,
                        int skip = -1) {
  fs::create_directories(dir / "data");
  std::ofstream yaml(dir / "sensor.yaml");
  yaml << "# General sensor definitions.\nsensor_type: camera\ncomment: VI-Sensor cam0 (MT9M034)\n"
       << "\n# Sensor extrinsics wrt. the body-frame.\nT_BS:\n  cols: 4\n  rows: 4\n  data: ["
       << t_bs << "]\n\n# Camera specific definitions.\n"
       << "rate_hz: 20\nresolution: [160, 120]\ncamera_model: pinhole\n"
       << "intrinsics: [100.0, 100.0, 79.5, 59.5] #fu, fv, cu, cv\n"
       << "distortion_model: radial-tangential\n"
       << "distortion_coefficients: [0.0, 0.0, 0.0, 0.0]\n";
  std::ofstream csv(dir / "data.csv", std::ios::binary);
  csv << "#timestamp [ns],filename\r\n";
  for (int i = 0; i < images; ++i) {
    if (i == skip) {
      continue;
    }
    const std::string name = std::to_string(1403636579763555584LL + i * 50000000LL) + ".png";
    csv << 1403636579763555584LL + i * 50000000LL << "," << name << "\r\n";
    write_random_png(dir / "data" / name, 160, 120, seed + i);
  }
}

constexpr const char* kIdentity =
    "1.0, 0.0, 0.0, 0.0,\n         0.0, 1.0, 0.0, 0.0,\n"
    "         0.0, 0.0, 1.0, 0.0,\n         0.0, 0.0, 0.0, 1.0";

TEST(EurocSource, ReadsTheFilesAsDistributedAndRectifiesWithTheirCalibration) {
  const fs::path dir = fs::path(::testing::TempDir()) / "homeward_euroc";
  fs::remove_all(dir);
  write_euroc_camera(dir / "mav0" / "cam0", kIdentity, 1);
  write_euroc_camera(dir / "mav0" / "cam1", "1,0,0,0.11, 0,1,0,0, 0,0,1,0, 0,0,0,1", 7);
  EurocSource source(dir.string(), {});
  EXPECT_EQ(source.remaining(), 3);
  auto f = new_frame();
  ASSERT_TRUE(camera::read_frame(source, *f)) << source.error();
  EXPECT_EQ(f->width, 160);
  EXPECT_EQ(f->t_ns, 1403636579763555584LL);
  EXPECT_NEAR(f->calibration.baseline_m, 0.11, 1e-9);
  EXPECT_NEAR(f->calibration.fx, 100.0, 1.0);
  // Ideal, already aligned cameras: rectification leaves the image (nearly) as it was.
  const cv::Mat original =
      cv::imread((dir / "mav0/cam0/data/1403636579763555584.png").string(), cv::IMREAD_GRAYSCALE);
  const cv::Mat rectified(120, 160, CV_8UC1, f->left);
  EXPECT_LT(cv::norm(original, rectified, cv::NORM_L1) / (160.0 * 120.0), 2.0);
  EXPECT_EQ(source.unpaired(), 0u);
}

TEST(EurocSource, UsesTBsForTheCameraExtrinsics) {
  // cam0 looking along the body's x (EuRoC's VI-sensor is mounted rotated): the camera's
  // optical axis z is the body's x. The rectified left camera keeps that pose.
  const fs::path dir = fs::path(::testing::TempDir()) / "homeward_euroc_tbs";
  fs::remove_all(dir);
  write_euroc_camera(dir / "mav0" / "cam0", "0,0,1,0.05, -1,0,0,-0.02, 0,-1,0,0.01, 0,0,0,1", 1);
  write_euroc_camera(dir / "mav0" / "cam1", "0,0,1,0.05, -1,0,0,-0.13, 0,-1,0,0.01, 0,0,0,1", 7);
  EurocSource source(dir.string(), {});
  EXPECT_NEAR(source.camera().baseline_m, 0.11, 1e-9);
  const cv::Matx44d T = source.T_body_camera();
  EXPECT_NEAR(T(0, 2), 1.0, 1e-9);  // optical axis along body x
  EXPECT_NEAR(T(1, 0), -1.0, 1e-9);
  EXPECT_NEAR(T(0, 3), 0.05, 1e-12);
  EXPECT_NEAR(T(1, 3), -0.02, 1e-12);
}

TEST(EurocSource, PairsByTimestampNotByPosition) {
  const fs::path dir = fs::path(::testing::TempDir()) / "homeward_euroc_gap";
  fs::remove_all(dir);
  write_euroc_camera(dir / "mav0" / "cam0", kIdentity, 1, 4, 1);  // left misses image 1
  write_euroc_camera(dir / "mav0" / "cam1", "1,0,0,0.11, 0,1,0,0, 0,0,1,0, 0,0,0,1", 7, 4, 2);
  // Refused unless asked, as KITTI's unpaired images are: a camera that lost frames is said.
  try {
    EurocSource refused(dir.string(), {});
    ADD_FAILURE() << "unpaired images dropped without a word";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("2 images without a partner"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("cam1/data/1403636579813555584.png"), std::string::npos)
        << e.what();
  }
  SourceOptions skip;
  skip.skip_bad_frames = true;
  EurocSource source(dir.string(), skip);
  EXPECT_EQ(source.remaining(), 2);  // images 0 and 3 have both eyes
  EXPECT_EQ(source.unpaired(), 2u);
  EXPECT_NE(source.describe().find("2 images without a partner"), std::string::npos);
  auto f = new_frame();
  ASSERT_TRUE(camera::read_frame(source, *f));
  ASSERT_TRUE(camera::read_frame(source, *f));
  EXPECT_EQ(f->t_ns, 1403636579763555584LL + 3 * 50000000LL);
}

// Each broken file is named with its line or key, and what was expected.
TEST(EurocSource, BrokenFilesSayWhatAndWhere) {
  const fs::path dir = fs::path(::testing::TempDir()) / "homeward_euroc_bad";
  auto expect_error = [&](const std::string& a, const std::string& b) {
    try {
      EurocSource source(dir.string(), {});
      ADD_FAILURE() << "accepted a broken file; expected '" << a << "' and '" << b << "'";
    } catch (const std::runtime_error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(a), std::string::npos) << m;
      EXPECT_NE(m.find(b), std::string::npos) << m;
    }
  };
  auto reset = [&] {
    fs::remove_all(dir);
    write_euroc_camera(dir / "mav0" / "cam0", kIdentity, 1);
    write_euroc_camera(dir / "mav0" / "cam1", "1,0,0,0.11, 0,1,0,0, 0,0,1,0, 0,0,0,1", 7);
  };
  const fs::path yaml = dir / "mav0" / "cam1" / "sensor.yaml";
  reset();
  {
    std::ifstream in(yaml);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    text.replace(text.find("[100.0, 100.0, 79.5, 59.5]"), 26, "[100.0, 100.0]");
    std::ofstream(yaml) << text;
  }
  expect_error("cam1/sensor.yaml (line 15)", "intrinsics must be a list of 4 numbers");
  reset();
  {
    std::ofstream out(yaml);
    out << "sensor_type: camera\nT_BS:\n  data: [1,0,0,0.11, 0,1,0,0, 0,0,1,0, 0,0,0,1]\n"
        << "resolution: [160, 120]\nintrinsics: [100.0, abc, 79.5, 59.5]\n"
        << "distortion_coefficients: [0.0, 0.0, 0.0, 0.0]\n";
  }
  expect_error("cam1/sensor.yaml (line 5)", "'abc', not a number");
  reset();
  std::ofstream(yaml) << "resolution: [160, 120\nintrinsics: [1\n";
  expect_error("cam1/sensor.yaml", "not valid YAML");
  reset();
  fs::remove(dir / "mav0" / "cam0" / "sensor.yaml");
  expect_error("cam0/sensor.yaml", "cannot be read");
  reset();
  std::ofstream(dir / "mav0" / "cam0" / "data.csv", std::ios::app) << "12x,foo.png\r\n";
  expect_error("cam0/data.csv line 5", "expected timestamp_ns,filename");
  // Numbers that parse but no camera has: each refused saying what is expected.
  auto with = [&](const std::string& from, const std::string& to) {
    reset();
    std::ifstream in(yaml);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_NE(text.find(from), std::string::npos) << from;
    text.replace(text.find(from), from.size(), to);
    std::ofstream(yaml) << text;
  };
  with("rate_hz: 20", "rate_hz: twenty");
  expect_error("cam1/sensor.yaml (line 12)", "rate_hz 'twenty' is not a number");
  with("rate_hz: 20", "rate_hz: .nan");
  expect_error("cam1/sensor.yaml", "rate_hz must be in (0, 1000] Hz");
  with("[0.0, 0.0, 0.0, 0.0]", "[1e6, 0.0, 0.0, 0.0]");
  expect_error("cam1/sensor.yaml", "distortion_coefficients are not a real lens's");
  with("1,0,0,0.11, 0,1,0,0, 0,0,1,0, 0,0,0,1", "2,0,0,0.11, 0,1,0,0, 0,0,1,0, 0,0,0,1");
  expect_error("cam1/sensor.yaml", "T_BS is not a rigid transform");
  with("1,0,0,0.11, 0,1,0,0, 0,0,1,0, 0,0,0,1", "-1,0,0,0.11, 0,1,0,0, 0,0,1,0, 0,0,0,1");
  expect_error("cam1/sensor.yaml", "determinant +1");
  with("resolution: [160, 120]", "resolution: [1, 1]");
  expect_error("cam1/sensor.yaml", "resolution must be whole pixels from 64x48");
  with("[100.0, 100.0, 79.5, 59.5]", "[-100.0, 100.0, 79.5, 59.5]");
  expect_error("cam1/sensor.yaml", "fu, fv must be positive");
  fs::remove_all(dir / "mav0");
  expect_error(dir.string(), "not a EuRoC MAV sequence");
}

TEST(KittiSource, ReadsCalibrationWithoutLabels) {
  const fs::path dir = write_kitti_images("homeward_kitti_unlabelled", 1);
  std::ofstream(dir / "calib.txt") << "100 0 32 0 0 100 24 0 0 0 1 0\n"
                                      "100 0 32 -50 0 100 24 0 0 0 1 0\n";
  KittiSource source(dir.string(), {});
  auto f = new_frame();
  ASSERT_TRUE(camera::read_frame(source, *f));
  EXPECT_NEAR(f->calibration.baseline_m, 0.5, 1e-12);
  EXPECT_NEAR(f->calibration.fx, 100.0, 1e-12);
}

// The ZED's factory calibration file, as the ZED SDK downloads it (a ZED's real VGA values).
void write_zed_conf(const fs::path& path) {
  std::ofstream(path) << "[LEFT_CAM_HD]\nfx=701.88\nfy=701.7\ncx=641.285\ncy=344.1835\n"
                         "k1=-0.175286\nk2=0.0283094\np1=6.68414e-05\np2=-0.000150431\n"
                         "k3=4.06032e-11\n"
                         "[LEFT_CAM_VGA]\nfx=350.94\nfy=350.85\ncx=336.1425\ncy=179.59175\n"
                         "k1=-0.175286\nk2=0.0283094\np1=6.68414e-05\np2=-0.000150431\n"
                         "k3=4.06032e-11\n"
                         "[RIGHT_CAM_VGA]\nfx=350.4825\nfy=350.555\ncx=332.2575\ncy=187.15675\n"
                         "k1=-0.172795\nk2=0.0265223\np1=0.000164482\np2=1.02174e-05\n"
                         "k3=-1.0484e-10\n"
                         "[STEREO]\nBaseline=119.978\nTY=0.0259812\nTZ=0.0158877\n"
                         "CV_VGA=0.00623976\nRX_VGA=-0.000916611\nRZ_VGA=0.000770041\n"
                         "[MISC]\nSensor_ID=0\n";
}

TEST(StereoCalibrationFile, ReadsTheZedFactoryFileForTheEyeSize) {
  const fs::path path = fs::path(::testing::TempDir()) / "SN8452341.conf";
  write_zed_conf(path);
  const StereoRig rig = read_stereo_calibration(path.string(), cv::Size(672, 376));
  EXPECT_DOUBLE_EQ(rig.left.K(0, 0), 350.94);
  EXPECT_DOUBLE_EQ(rig.right.K(1, 2), 187.15675);
  EXPECT_EQ(rig.left.distortion.size(), 5u);
  EXPECT_NEAR(rig.r_right_left_in_right[0], -0.119978, 1e-9);
  const StereoRectifier rectifier(rig);
  EXPECT_NEAR(rectifier.camera().baseline_m, 0.11998, 1e-4);
  EXPECT_NEAR(rectifier.camera().fx, 350.0, 15.0);
  // HD has a left section but no right one: the error says which section is missing.
  try {
    read_stereo_calibration(path.string(), cv::Size(1280, 720));
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no [RIGHT_CAM_HD] section"), std::string::npos)
        << e.what();
  }
  try {
    read_stereo_calibration(path.string(), cv::Size(640, 480));
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no calibration for 640x480"), std::string::npos);
  }
  std::ofstream(path, std::ios::app) << "[STEREO]\nBaseline=12O\n";
  try {
    read_stereo_calibration(path.string(), cv::Size(672, 376));
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("[STEREO] Baseline = '12O' is not a finite number"),
              std::string::npos)
        << e.what();
  }
}

TEST(StereoCalibrationFile, ReadsAnOpenCvStereoCalibration) {
  const fs::path path = fs::path(::testing::TempDir()) / "stereo.yaml";
  {
    cv::FileStorage fs(path.string(), cv::FileStorage::WRITE);
    fs << "image_width" << 672 << "image_height" << 376;
    fs << "M1" << cv::Mat(cv::Matx33d(350, 0, 336, 0, 350, 188, 0, 0, 1));
    fs << "D1" << cv::Mat(cv::Matx<double, 1, 5>(-0.17, 0.028, 0, 0, 0));
    fs << "M2" << cv::Mat(cv::Matx33d(351, 0, 332, 0, 351, 187, 0, 0, 1));
    fs << "D2" << cv::Mat(cv::Matx<double, 1, 5>(-0.17, 0.026, 0, 0, 0));
    fs << "R" << cv::Mat(cv::Matx33d::eye());
    fs << "T" << cv::Mat(cv::Vec3d(-0.12, 0, 0));
  }
  const StereoRig rig = read_stereo_calibration(path.string(), cv::Size(672, 376));
  EXPECT_NEAR(StereoRectifier(rig).camera().baseline_m, 0.12, 1e-9);
  EXPECT_THROW(read_stereo_calibration(path.string(), cv::Size(1280, 720)), std::runtime_error);
  // Written by hand, without OpenCV's directive, and missing T.
  const fs::path bad = fs::path(::testing::TempDir()) / "stereo_bad.yaml";
  std::ofstream(bad) << "image_width: 672\nimage_height: 376\n"
                        "M1: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n"
                        "  data: [350, 0, 336, 0, 350, 188, 0, 0, 1]\n"
                        "M2: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n"
                        "  data: [350, 0, 336, 0, 350, 188, 0, 0, 1]\n"
                        "D1: !!opencv-matrix\n  rows: 1\n  cols: 4\n  dt: d\n  data: [0, 0, 0, 0]\n"
                        "D2: !!opencv-matrix\n  rows: 1\n  cols: 4\n  dt: d\n  data: [0, 0, 0, 0]\n"
                        "R: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n"
                        "  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n";
  try {
    read_stereo_calibration(bad.string(), {});
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("stereo_bad.yaml: no T or translation"), std::string::npos)
        << e.what();
  }
}

TEST(V4l2Source, NeedsItsCalibration) {
  try {
    open_stereo_source("v4l2:/dev/video0:672x376");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("needs its calibration"), std::string::npos);
  }
}

TEST(V4l2Source, MissingDeviceIsAClearError) {
  try {
    const fs::path path = fs::path(::testing::TempDir()) / "SN1.conf";
    write_zed_conf(path);
    SourceOptions options;
    options.calibration_file = path.string();
    open_stereo_source("v4l2:/dev/homeward-no-video:672x376", options);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/homeward-no-video"), std::string::npos);
  }
}

}  // namespace
}  // namespace homeward

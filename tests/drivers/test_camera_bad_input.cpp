// Bad dataset input is refused before a frame is played, with the file, the line or the frame
// numbers and what was expected: unpaired images, gaps in the numbering, non-finite
// calibration, frame ranges outside the dataset, impossible image sizes; an undecodable image
// ends the run naming it, or is skipped and counted when asked.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "homeward/camera/frame_from_source.hpp"
#include "homeward/drivers/camera/kitti_source.hpp"
#include "homeward/drivers/camera/stereo_source.hpp"

namespace homeward {
namespace {

using namespace drivers;
namespace fs = std::filesystem;

constexpr const char* kCalib =
    "P0: 100 0 32 0 0 100 24 0 0 0 1 0\n"
    "P1: 100 0 32 -50 0 100 24 0 0 0 1 0\n";

// A KITTI folder with the given left and right frame numbers.
fs::path write_kitti(const std::string& name, const std::vector<int>& left,
                     const std::vector<int>& right, const std::string& calib = kCalib) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("homeward_bad_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir / "image_0");
  fs::create_directories(dir / "image_1");
  auto write = [](const fs::path& path, int seed) {
    cv::Mat img(48, 64, CV_8UC1);
    cv::RNG rng(static_cast<uint64_t>(seed));
    rng.fill(img, cv::RNG::UNIFORM, 0, 255);
    cv::imwrite(path.string(), img);
  };
  char file[16];
  for (int i : left) {
    std::snprintf(file, sizeof(file), "%06d.png", i);
    write(dir / "image_0" / file, i);
  }
  for (int i : right) {
    std::snprintf(file, sizeof(file), "%06d.png", i);
    write(dir / "image_1" / file, i + 100);
  }
  std::ofstream(dir / "calib.txt") << calib;
  return dir;
}

std::string error_of(const fs::path& dir, const SourceOptions& options = {}) {
  try {
    KittiSource source(dir.string(), options);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

#define EXPECT_SAYS(text, part) \
  EXPECT_NE(std::string(text).find(part), std::string::npos) << "the error was: " << (text)

TEST(KittiBadInput, ImagesWithoutAPartnerAreNamedNotPairedByPosition) {
  // Left 8 and right 9 missing: by position, left 9 would have been paired with right 8.
  const auto dir =
      write_kitti("unpaired", {0, 1, 2, 3, 4, 5, 6, 7, 9}, {0, 1, 2, 3, 4, 5, 6, 7, 8});
  const std::string e = error_of(dir);
  EXPECT_SAYS(e, "2 images without a partner");
  EXPECT_SAYS(e, "image_0/000009.png");
  EXPECT_SAYS(e, "image_1/000008.png");
}

// 1x1 images ended in a raw OpenCV assertion inside the feature extractor; now the first
// frame's source says the size and the smallest the pipeline works on.
TEST(KittiBadInput, ImagesTooSmallToFindFeaturesInAreRefusedNamingTheirSize) {
  const fs::path dir = write_kitti("tiny", {0, 1}, {0, 1});
  for (const char* eye : {"image_0", "image_1"}) {
    for (const char* file : {"000000.png", "000001.png"}) {
      cv::imwrite((dir / eye / file).string(), cv::Mat(1, 1, CV_8UC1, cv::Scalar(7)));
    }
  }
  KittiSource source(dir.string(), {});
  auto frame = std::make_unique<ipc::StereoFrame>();
  EXPECT_FALSE(camera::read_frame(source, *frame));
  EXPECT_SAYS(source.error(), "000000.png: 1x1 is smaller than the 64x48 the pipeline works on");
}

TEST(KittiBadInput, AGapInTheNumberingIsReportedWithItsNumbers) {
  const auto dir = write_kitti("gap", {0, 1, 2, 5, 6}, {0, 1, 2, 5, 6});
  const std::string e = error_of(dir);
  EXPECT_SAYS(e, "frames missing from the numbering (3, 4)");
}

TEST(KittiBadInput, ANonFiniteCalibrationNumberIsRefusedWithItsLine) {
  const auto first =
      write_kitti("nan_first", {0, 1}, {0, 1},
                  "nan 0 32 0 0 100 24 0 0 0 1 0\n100 0 32 -50 0 100 24 0 0 0 1 0\n");
  const std::string e = error_of(first);
  EXPECT_SAYS(e, "calib.txt line 1 (P0)");
  EXPECT_SAYS(e, "'nan' is not a finite number");
  const auto inf =
      write_kitti("inf", {0, 1}, {0, 1},
                  "P0: 100 0 32 0 0 100 24 0 0 0 1 0\nP1: 100 0 inf -50 0 100 24 0 0 0 1 0\n");
  EXPECT_SAYS(error_of(inf), "calib.txt line 2 (P1): 'inf' is not a finite number");
  const auto short_line =
      write_kitti("short", {0, 1}, {0, 1}, "P0: 100 0 32 0 0 100 24 0 0 0 1\nP1: 1 2\n");
  EXPECT_SAYS(error_of(short_line), "expected 12 numbers, found 11");
}

TEST(KittiBadInput, AFrameRangeOutsideTheDatasetNamesItsSize) {
  const auto dir = write_kitti("range", {0, 1, 2}, {0, 1, 2});
  SourceOptions options;
  options.frames = parse_frame_range("100:200");
  EXPECT_SAYS(error_of(dir, options), "has 3 frames (0:3)");
  options.frames = parse_frame_range("1:5");
  EXPECT_SAYS(error_of(dir, options), "frames 1:5 are outside the dataset");
  options.frames = parse_frame_range("1:3");
  EXPECT_EQ(error_of(dir, options), "");
}

TEST(KittiBadInput, FrameRangesAndImageSizesAreParsedStrictly) {
  EXPECT_THROW(parse_frame_range("0:5:-1"), std::invalid_argument);  // stoull took it as 2^64-1
  EXPECT_THROW(parse_frame_range("-3:5"), std::invalid_argument);
  EXPECT_THROW(parse_frame_range("5:5"), std::invalid_argument);
  uint16_t w = 0;
  uint16_t h = 0;
  parse_image_size("672x376", w, h);
  EXPECT_EQ(w, 672);
  EXPECT_EQ(h, 376);
  for (const char* bad :
       {"672", "0x0", "abc", "672x-376", "672x", "x376", "99999x376", "6 72x376", "32x24"}) {
    try {
      parse_image_size(bad, w, h);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_SAYS(e.what(), std::string("'") + bad + "'");
    }
  }
}

TEST(KittiBadInput, AnUndecodableImageEndsTheRunNamingItOrIsSkippedAndCounted) {
  const auto dir = write_kitti("corrupt", {0, 1, 2, 3}, {0, 1, 2, 3});
  std::ofstream(dir / "image_1" / "000002.png", std::ios::trunc) << "not a PNG";
  auto frame = std::make_unique<ipc::StereoFrame>();
  {
    KittiSource source(dir.string(), {});
    ASSERT_TRUE(camera::read_frame(source, *frame));
    ASSERT_TRUE(camera::read_frame(source, *frame));
    EXPECT_FALSE(camera::read_frame(source, *frame));
    EXPECT_SAYS(source.error(), "image_1/000002.png: cannot be decoded");
  }
  SourceOptions skip;
  skip.skip_bad_frames = true;
  KittiSource source(dir.string(), skip);
  std::vector<std::size_t> played;
  while (camera::read_frame(source, *frame)) {
    played.push_back(source.last_index());
  }
  EXPECT_EQ(played, (std::vector<std::size_t>{0, 1, 3}));
  EXPECT_EQ(source.skipped_frames(), 1u);
  EXPECT_EQ(source.error(), "");
}

}  // namespace
}  // namespace homeward

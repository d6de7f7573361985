#include "homeward/perception/stereo_front_end.hpp"

#include "homeward/common/clock.hpp"
#include "homeward/perception/stereo_block_matching.hpp"

namespace homeward::perception {
namespace {

double ms_since(int64_t t0) { return static_cast<double>(monotonic_now_ns() - t0) / 1e6; }

class CpuFrontEnd final : public StereoFrontEnd {
 public:
  CpuFrontEnd(const FeatureConfig& features, const StereoConfig& stereo)
      : stereo_(stereo), extractor_(make_feature_extractor(features)), block_matcher_(stereo) {}

  StereoLandmarks landmarks(const cv::Mat& left, const cv::Mat& right,
                            const StereoCamera& calibration, MonoFeatures* unmatched,
                            FrontEndTiming& timing) override {
    int64_t t0 = monotonic_now_ns();
    const Features fl = extractor_->extract(left);
    timing.extraction_left_ms = ms_since(t0);
    if (stereo_.method == "block") {
      t0 = monotonic_now_ns();
      StereoLandmarks lm = block_matcher_.match(fl, left, right, calibration, unmatched);
      timing.stereo_ms = ms_since(t0);
      return lm;
    }
    t0 = monotonic_now_ns();
    const Features fr = extractor_->extract_candidates(right);
    timing.extraction_right_ms = ms_since(t0);
    t0 = monotonic_now_ns();
    StereoLandmarks lm =
        match_stereo(fl, fr, calibration, stereo_, extractor_->norm_type(), left, right, unmatched);
    timing.stereo_ms = ms_since(t0);
    return lm;
  }

  std::vector<std::pair<int, int>> match(const cv::Mat& reference, const cv::Mat& current,
                                         const MatchCriteria& criteria,
                                         const GuidedSearch* search) override {
    if (search != nullptr && criteria.norm_type == cv::NORM_HAMMING) {
      return match_descriptors_near(reference, current, criteria, *search);
    }
    return match_descriptors(reference, current, criteria);
  }

  int norm_type() const override { return extractor_->norm_type(); }

 private:
  StereoConfig stereo_;
  std::unique_ptr<FeatureExtractor> extractor_;
  StereoBlockMatcher block_matcher_;
};

}  // namespace

std::unique_ptr<StereoFrontEnd> make_cpu_front_end(const FeatureConfig& features,
                                                   const StereoConfig& stereo) {
  return std::make_unique<CpuFrontEnd>(features, stereo);
}

}  // namespace homeward::perception

#pragma once
// The paper's figures for one run, drawn with OpenCV into PNG files: the top-down map of the
// learned and returned paths over the village, the cross-track error along the return, the
// localization inliers per keyframe, and the camera's against the vehicle's orientation error.

#include <string>
#include <vector>

#include "homeward/hil/mission_report.hpp"
#include "homeward/hil/world.hpp"

namespace homeward::hil {

struct Series {
  std::vector<double> x;
  std::vector<double> y;
  unsigned char b = 0, g = 0, r = 0;
  std::string label;
  bool points = false;  // markers instead of a line
};

/// An x-y plot with axes, ticks, labels and a legend.
void write_line_plot(const std::string& path, const std::string& title, const std::string& x_label,
                     const std::string& y_label, const std::vector<Series>& series,
                     double y_min = 0.0);

/// Box plots, one box (median, quartiles, whiskers at 1.5 IQR) per group.
void write_box_plot(const std::string& path, const std::string& title, const std::string& x_label,
                    const std::string& y_label, const std::vector<std::string>& groups,
                    const std::vector<std::vector<double>>& values);

void write_mission_plots(const MissionRecord& r, const CrossTrack& xt,
                         const std::vector<Container>& containers, const std::string& dir);

}  // namespace homeward::hil

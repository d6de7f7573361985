#pragma once
// Stereo calibration files as the tools that make them write them:
//
//  - the ZED's factory calibration, SN<serial>.conf (an INI file with [LEFT_CAM_<RES>],
//    [RIGHT_CAM_<RES>] sections of fx fy cx cy k1 k2 p1 p2 k3 per resolution and a [STEREO]
//    section: Baseline, TY, TZ in millimetres, and the rotation RX_<RES>, CV_<RES>, RZ_<RES> as a
//    rotation vector). The section is picked by the eye's image size (VGA 672x376, HD 1280x720,
//    FHD 1920x1080, 2K 2208x1242, and the ZED X's SVGA 960x600 and FHD1200 1920x1200).
//  - an OpenCV stereo calibration (cv::FileStorage YAML or XML, as OpenCV's stereo_calib sample
//    and most calibration tools write it): M1 D1 M2 D2 (or camera_matrix_left, ... ) and R T,
//    with the image size in image_width / image_height (or width / height).
//
// Every error names the file, the section or key, and what was expected.

#include <string>

#include "homeward/drivers/camera/stereo_rig.hpp"

namespace homeward::drivers {

/// The ZED's SN<serial>.conf for eyes of eye_size. Throws std::runtime_error.
StereoRig read_zed_calibration(const std::string& path, cv::Size eye_size);
/// An OpenCV stereo calibration YAML/XML. eye_size, when not empty, must match the file's.
StereoRig read_opencv_stereo_calibration(const std::string& path, cv::Size eye_size);
/// By extension: .conf is the ZED's, .yaml .yml .xml OpenCV's.
StereoRig read_stereo_calibration(const std::string& path, cv::Size eye_size);

}  // namespace homeward::drivers

#pragma once
// The simulated test sites, generated from a seed around a route. Frame: the bench's world is
// ENU with its origin at the launch point, ground at z = 0.
//   village:   flat grass with shipping containers standing as buildings along narrow alleys
//              and the containers' shadows, richly textured;
//   grassland: the paper's Suffield field: low-contrast grass on a micro-relief that the sun
//              shades (moving the sun changes how every patch looks), vehicle tracks, a few bushes
//              and a fence line, and little else for features to lock on to.
//
// Textures are what feature detection sees, so they carry detail at every scale the camera
// meets between 5 and 25 m (metre-scale patches down to centimetre grain) and never repeat.
// The light is separate from the albedo: the sun's shadows on the ground and the faces' shading
// are baked from a Lighting that can change between the learn and the return (set_lighting),
// the geometry and the albedo staying the same.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "homeward/common/config.hpp"
#include "homeward/hil/texture.hpp"

namespace homeward::hil {

struct WorldConfig {
  double texel_m = 0.05;            // ground texture resolution
  double wall_texel_m = 0.02;       // container texture resolution
  double margin_m = 60.0;           // textured ground beyond the route's bounding box
  double alley_half_width_m = 4.0;  // free corridor either side of the route
  double row_gap_min_m = 1.0;       // gaps between containers in a row
  double row_gap_max_m = 9.0;
  double scatter_per_hectare = 12.0;  // containers away from the alleys
  std::string kind = "village";       // village | grassland (the scenario's world.kind)

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

/// The sun and the scene's brightness.
struct Lighting {
  double sun_azimuth_deg = 135.0;  // from east, counter-clockwise
  double sun_elevation_deg = 50.0;
  double exposure_ev = 0.0;  // scene brightness in stops; the camera's auto-exposure answers it

  /// The sun's direction, a unit vector towards it (ENU).
  Eigen::Vector3d sun() const;
  bool operator==(const Lighting& o) const {
    return sun_azimuth_deg == o.sun_azimuth_deg && sun_elevation_deg == o.sun_elevation_deg &&
           exposure_ev == o.exposure_ev;
  }
  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

/// An ISO 40 ft high-cube container: 12.19 x 2.44 x 2.90 m; a 20 ft: 6.06 x 2.44 x 2.59 m.
struct Container {
  Eigen::Vector2d centre{0.0, 0.0};
  double yaw = 0.0;  // of the long axis, from east
  double length = 12.19;
  double width = 2.44;
  double height = 2.59;
  float shade = 1.0f;                        // paint brightness
  Eigen::Vector2f atlas_offset{0.0f, 0.0f};  // where its faces sample the wall texture, texels
};

/// One planar rectangle of a container: origin + s * e1 + h * e2, 0 <= s <= 1, 0 <= h <= 1.
struct Face {
  Eigen::Vector3d origin;
  Eigen::Vector3d e1;
  Eigen::Vector3d e2;
  Eigen::Vector3d normal;   // outward
  float brightness = 1.0f;  // shade times the light on it
  float shade = 1.0f;       // the paint's albedo
  Eigen::Vector2f atlas_offset;
};

class World {
 public:
  World(const WorldConfig& config, const Lighting& lighting, uint32_t seed,
        const std::vector<Eigen::Vector2d>& route);

  /// Relights the same scene: the shadows on the ground and the faces' shading.
  void set_lighting(const Lighting& lighting);
  const Lighting& lighting() const { return lighting_; }
  /// 2^exposure_ev: the scene's radiance relative to the albedo.
  double radiance_scale() const { return std::exp2(lighting_.exposure_ev); }

  const WorldConfig& config() const { return config_; }
  const std::vector<Container>& containers() const { return containers_; }
  const std::vector<Face>& faces() const { return faces_; }
  const Texture& ground() const { return ground_; }
  const Texture& walls() const { return walls_; }
  /// World coordinates of the ground texture's texel (0, 0) corner.
  const Eigen::Vector2d& ground_origin() const { return ground_origin_; }
  Eigen::Vector2d ground_extent_m() const;

  /// True when p is inside a container (or below the ground).
  bool collides(const Eigen::Vector3d& p) const;

 private:
  void place_containers(const std::vector<Eigen::Vector2d>& route, uint32_t seed);
  void place_grassland_objects(const std::vector<Eigen::Vector2d>& route, uint32_t seed);
  void make_ground(const std::vector<Eigen::Vector2d>& route, uint32_t seed);
  void make_relief(int width, int height, std::mt19937& rng);
  static float relief_shading(int8_t slope_x, int8_t slope_y, const Eigen::Vector3d& sun);
  void shade_ground();
  void make_walls(uint32_t seed);
  void make_faces();
  void shade_faces();

  WorldConfig config_;
  Lighting lighting_;
  // The ground before the sun's shadows, unquantised: shading it and rounding once gives the very
  // texels an unlit-then-shadowed bake gave, whatever the light (4 bytes a texel).
  std::vector<float> ground_albedo_;
  std::vector<int8_t> relief_x_, relief_y_;  // the field's slopes, 1/100 (empty: flat)
  std::vector<Container> containers_;
  std::vector<Face> faces_;
  Texture ground_;
  Texture walls_;
  Eigen::Vector2d ground_origin_{0.0, 0.0};
  Eigen::Vector2d ground_size_m_{0.0, 0.0};
};

}  // namespace homeward::hil

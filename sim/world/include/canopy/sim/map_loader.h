#pragma once

/// Reads maps in ROS's map_server format: a YAML file (image, resolution, origin, negate,
/// occupied_thresh, free_thresh, mode) naming an 8-bit PGM (P5 or P2). docs/simulator.md has the
/// format. Every problem throws MapError with a message naming the file and the problem.

#include <stdexcept>
#include <string>

#include "canopy/sim/occupancy_grid.h"

namespace canopy::sim {

class MapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class MapMode { Trinary, Scale };

/// The YAML file's fields, the image path resolved against the YAML file's folder.
struct MapMetadata {
  std::string image;
  double resolution = 0.0;
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  bool negate = false;
  double occupied_thresh = 0.65;
  double free_thresh = 0.196;
  MapMode mode = MapMode::Trinary;
};

/// An 8-bit greyscale image, rows top first.
struct GreyImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;
};

MapMetadata readMapMetadata(const std::string& yaml_path);
GreyImage readPgm(const std::string& path);
/// Thresholds the image into a grid (the image's first row is the top of the map).
OccupancyGrid gridFromImage(const GreyImage& image, const MapMetadata& meta);
/// readMapMetadata + readPgm + gridFromImage.
OccupancyGrid loadMap(const std::string& yaml_path);

}  // namespace canopy::sim

#pragma once

// Shared helpers of the simulator's unit tests: scratch files and an independent, exact check
// that a path touches no blocked cell.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "canopy/sim/costmap.h"

namespace canopy::sim::test {

inline std::string sourcePath(const std::string& relative) {
  return std::string(CANOPY_SOURCE_DIR) + "/" + relative;
}

/// A fresh folder per test, removed at the end.
class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            (std::string("canopy_sim_") + info->test_suite_name() + "_" + info->name() + "_" +
             std::to_string(std::random_device{}()));
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() { std::filesystem::remove_all(path_); }
  std::string write(const std::string& name, const std::string& content) const {
    const auto file = path_ / name;
    std::ofstream(file, std::ios::binary) << content;
    return file.string();
  }
  std::string path(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

/// True when the segment a-b passes through the interior of the square [lo, hi]
/// (Liang-Barsky clipping against the open square): written independently of grid_path.cpp.
inline bool segmentEntersSquare(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  double t0 = 0.0, t1 = 1.0;
  const Eigen::Vector2d d = b - a;
  for (int axis = 0; axis < 2; ++axis) {
    if (std::abs(d[axis]) < 1e-15) {
      if (a[axis] <= lo[axis] || a[axis] >= hi[axis]) return false;
      continue;
    }
    double ta = (lo[axis] - a[axis]) / d[axis], tb = (hi[axis] - a[axis]) / d[axis];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 >= t1) return false;
  }
  return t1 - t0 > 1e-12;
}

/// Every blocked cell whose interior a segment of `points` enters, as "(x, y)" text.
inline std::vector<std::string> blockedCellsOnPath(const Costmap& map,
                                                   const std::vector<Eigen::Vector2d>& points) {
  std::vector<std::string> hits;
  const double res = map.resolution();
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    const Eigen::Vector2d a = points[i], b = points[i + 1];
    const Cell c0 = map.cellAt(a.cwiseMin(b)), c1 = map.cellAt(a.cwiseMax(b));
    for (int y = c0.y - 1; y <= c1.y + 1; ++y) {
      for (int x = c0.x - 1; x <= c1.x + 1; ++x) {
        if (!map.blocked({x, y})) continue;
        const Eigen::Vector2d lo = map.origin() + res * Eigen::Vector2d(x, y);
        if (segmentEntersSquare(a, b, lo, lo + Eigen::Vector2d::Constant(res))) {
          hits.push_back("segment " + std::to_string(i) + " cell (" + std::to_string(x) + ", " +
                         std::to_string(y) + ")");
        }
      }
    }
  }
  return hits;
}

}  // namespace canopy::sim::test

// The only translation unit that includes OMPL (its headers are slow to compile).

#include "canopy/sim/global_planner.h"

#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/datastructures/NearestNeighborsLinear.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>

#include <chrono>
#include <cmath>

#include "canopy/sim/grid_path.h"

namespace canopy::sim {

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace {

/// Uniform samples from a seeded generator, so a plan depends on the seed alone.
class SeededSampler final : public ob::RealVectorStateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, std::uint32_t seed) : RealVectorStateSampler(space) {
    rng_.setLocalSeed(seed);
  }
};

/// RRTConnect with its own generator seeded and a deterministic nearest-neighbour structure
/// (GNAT picks pivots at random).
class SeededRRTConnect final : public og::RRTConnect {
 public:
  SeededRRTConnect(const ob::SpaceInformationPtr& si, std::uint32_t seed) : RRTConnect(si) {
    rng_.setLocalSeed(seed);
    setNearestNeighbors<ompl::NearestNeighborsLinear>();
  }
};

/// The nearest free cell centre within `reach` cells of a blocked start, if any: a robot that
/// finds itself inside an inflated band (an obstacle appeared next to it) can still leave it.
std::optional<Eigen::Vector2d> escapeFrom(const Costmap& map, const Eigen::Vector2d& start,
                                          int reach) {
  const Cell s = map.cellAt(start);
  std::optional<Eigen::Vector2d> best;
  double best_distance = std::numeric_limits<double>::infinity();
  for (int dy = -reach; dy <= reach; ++dy) {
    for (int dx = -reach; dx <= reach; ++dx) {
      const Cell c{s.x + dx, s.y + dy};
      if (map.blocked(c)) continue;
      const double d = (map.cellCenter(c) - start).norm();
      if (d < best_distance) {
        best_distance = d;
        best = map.cellCenter(c);
      }
    }
  }
  return best;
}

/// OMPL's answer, or nothing when it finds no exact solution in time.
std::vector<Eigen::Vector2d> omplPath(const Costmap& map, const Eigen::Vector2d& start,
                                      const Eigen::Vector2d& goal, const PlanOptions& options) {
  auto space = std::make_shared<ob::RealVectorStateSpace>(2);
  ob::RealVectorBounds bounds(2);
  bounds.setLow(0, map.origin().x());
  bounds.setLow(1, map.origin().y());
  bounds.setHigh(0, map.origin().x() + map.width() * map.resolution());
  bounds.setHigh(1, map.origin().y() + map.height() * map.resolution());
  space->setBounds(bounds);
  const std::uint32_t seed = options.seed;
  space->setStateSamplerAllocator([seed](const ob::StateSpace* s) -> ob::StateSamplerPtr {
    return std::make_shared<SeededSampler>(s, seed);
  });
  og::SimpleSetup setup(space);
  setup.setStateValidityChecker([&map](const ob::State* state) {
    const auto* v = state->as<ob::RealVectorStateSpace::StateType>();
    return !map.blockedAt({v->values[0], v->values[1]});
  });
  setup.getSpaceInformation()->setStateValidityCheckingResolution(options.check_resolution);
  setup.setPlanner(std::make_shared<SeededRRTConnect>(setup.getSpaceInformation(), seed));
  ob::ScopedState<ob::RealVectorStateSpace> from(space), to(space);
  from[0] = start.x();
  from[1] = start.y();
  to[0] = goal.x();
  to[1] = goal.y();
  setup.setStartAndGoalStates(from, to);
  // RRTConnect asks the condition once per iteration; counting the questions bounds the
  // iterations (OMPL 1.5 has no iteration condition of its own).
  const ob::PlannerStatus status =
      options.max_iterations > 0
          ? setup.solve(ob::PlannerTerminationCondition(
                [asked = std::uint32_t{0}, limit = options.max_iterations]() mutable {
                  return ++asked > limit;
                }))
          : setup.solve(options.time_limit);
  if (status != ob::PlannerStatus::EXACT_SOLUTION) return {};
  std::vector<Eigen::Vector2d> points;
  for (const ob::State* s : setup.getSolutionPath().getStates()) {
    const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
    points.emplace_back(v->values[0], v->values[1]);
  }
  return points;
}

}  // namespace

PlanResult planPath(const Costmap& map, const Eigen::Vector2d& start, const Eigen::Vector2d& goal,
                    const PlanOptions& options) {
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  const auto began = std::chrono::steady_clock::now();
  PlanResult result;
  const auto finish = [&](PlanResult r) {
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
    return r;
  };
  if (map.blockedAt(goal)) {
    result.error = "goal blocked";
    return finish(result);
  }
  Eigen::Vector2d from = start;
  std::vector<Eigen::Vector2d> prefix;
  if (map.blockedAt(start)) {
    const int reach = static_cast<int>(std::ceil(map.radius() / map.resolution())) + 1;
    const auto escape = escapeFrom(map, start, reach);
    if (!escape) {
      result.error = "start blocked";
      return finish(result);
    }
    prefix.push_back(start);
    from = *escape;
  }

  if (segmentClear(map, from, goal)) {
    // In straight sight: nothing to plan.
    result.ok = true;
    result.points = std::move(prefix);
    result.points.push_back(from);
    result.points.push_back(goal);
    return finish(result);
  }
  std::vector<Eigen::Vector2d> raw = omplPath(map, from, goal, options);
  std::vector<Eigen::Vector2d> checked;
  if (raw.empty()) {
    // OMPL found nothing in time: the exact grid search decides whether a path exists.
    checked = gridSearch(map, from, goal);
  } else {
    // The exact check, segment by segment, independent of OMPL's sampling motion validator.
    checked.push_back(raw.front());
    for (std::size_t i = 0; i + 1 < raw.size(); ++i) {
      if (segmentClear(map, raw[i], raw[i + 1])) {
        checked.push_back(raw[i + 1]);
        continue;
      }
      ++result.repaired_segments;
      const std::vector<Eigen::Vector2d> detour = gridSearch(map, raw[i], raw[i + 1]);
      if (detour.empty()) {
        checked = gridSearch(map, from, goal);
        break;
      }
      checked.insert(checked.end(), detour.begin() + 1, detour.end());
    }
  }
  if (checked.empty()) {
    result.error = "no path";
    return finish(result);
  }
  checked = shortcut(map, checked);
  if (!pathClear(map, checked)) {
    // Unreachable unless grid_path is wrong: never hand out a path that was not verified.
    result.error = "internal error: the planned path failed the exact check";
    return finish(result);
  }
  result.ok = true;
  result.points = std::move(prefix);
  result.points.insert(result.points.end(), checked.begin(), checked.end());
  return finish(result);
}

}  // namespace canopy::sim

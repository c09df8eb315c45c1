// Planning time per goal: OMPL RRTConnect + the exact check + shortcutting, as
// ComputePathToPose runs it, on the lab (the patrol's four goals in turn) and the warehouse
// (corner to corner, through the aisles). One iteration is one plan.

#include <benchmark/benchmark.h>

#include <memory>

#include "canopy/sim/costmap.h"
#include "canopy/sim/global_planner.h"
#include "canopy/sim/map_loader.h"
#include "canopy/sim/simulator.h"

namespace {

using canopy::sim::Costmap;
using canopy::sim::PlanOptions;

struct Query {
  Eigen::Vector2d from, to;
};

void plan(benchmark::State& state, const char* map_file, const std::vector<Query>& queries) {
  const Costmap map(canopy::sim::loadMap(std::string(CANOPY_SOURCE_DIR) + "/" + map_file), 0.25);
  PlanOptions options;
  std::size_t i = 0;
  std::int64_t repaired = 0, points = 0, failed = 0;
  for (auto _ : state) {
    const Query& q = queries[i % queries.size()];
    options.seed = static_cast<std::uint32_t>(i++);
    const auto result = canopy::sim::planPath(map, q.from, q.to, options);
    failed += result.ok ? 0 : 1;
    repaired += result.repaired_segments;
    points += static_cast<std::int64_t>(result.points.size());
    benchmark::DoNotOptimize(result);
  }
  const auto n = static_cast<double>(state.iterations());
  state.counters["repaired_per_plan"] = static_cast<double>(repaired) / n;
  state.counters["points_per_plan"] = static_cast<double>(points) / n;
  state.counters["failed"] = static_cast<double>(failed);
}

void bmPlanLab(benchmark::State& state) {
  const std::vector<Query> edges = {{{1, 1}, {9, 1}}, {{9, 1}, {9, 5}}, {{9, 5}, {1, 5}},
                                    {{1, 5}, {1, 1}}, {{1, 1}, {9, 5}}, {{9, 1}, {1, 5}}};
  plan(state, "examples/maps/lab.yaml", edges);
}
BENCHMARK(bmPlanLab)->Unit(benchmark::kMillisecond);

void bmPlanWarehouse(benchmark::State& state) {
  const std::vector<Query> trips = {
      {{1, 1}, {19, 13}}, {{19, 1}, {1, 13}}, {{1, 7.4}, {19, 9.8}}, {{9.5, 1}, {9.5, 12}}};
  plan(state, "examples/maps/warehouse.yaml", trips);
}
BENCHMARK(bmPlanWarehouse)->Unit(benchmark::kMillisecond);

/// Not planning but its context: the cost of one simulated second of a robot following a path
/// on the lab (100 physics steps with the follower, the costmap checks and the contact test).
void bmSimulateOneSecondFollowing(benchmark::State& state) {
  canopy::sim::WorldConfig world =
      canopy::sim::loadWorld(std::string(CANOPY_SOURCE_DIR) + "/examples/maps/lab.world.yaml");
  std::unique_ptr<canopy::sim::Simulator> sim;
  std::chrono::nanoseconds t{0};
  for (auto _ : state) {
    if (!sim || sim->state().nav_state == canopy::sim::NavState::Idle) {
      state.PauseTiming();
      sim = std::make_unique<canopy::sim::Simulator>(world, "r1");
      t = std::chrono::nanoseconds{0};
      sim->follow(sim->plan({9.0, 5.0, 0.0}).points);
      state.ResumeTiming();
    }
    t += std::chrono::seconds(1);
    sim->advanceTo(t);
  }
}
BENCHMARK(bmSimulateOneSecondFollowing)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();

# Global planning time per goal on the lab and warehouse maps (Google Benchmark; run on demand,
# Release build; docs/performance.md "Simulator"):
#   cmake --build build-rel --target canopy_sim_planning_bench
#   build-rel/bench/sim/planning/canopy_sim_planning_bench --benchmark_repetitions=5 \
#     --benchmark_report_aggregates_only=true
find_package(benchmark REQUIRED)
add_executable(canopy_sim_planning_bench planning_bench.cpp)
target_link_libraries(canopy_sim_planning_bench PRIVATE canopy::sim benchmark::benchmark
                                                        canopy::warnings)
target_compile_definitions(canopy_sim_planning_bench PRIVATE CANOPY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

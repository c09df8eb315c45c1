# Engine benchmarks (Google Benchmark). Run on demand, never as a ctest test; build in Release:
#   cmake -S . -B build-rel -DCMAKE_BUILD_TYPE=Release && cmake --build build-rel --target canopy_engine_bench
#   build-rel/.../canopy_engine_bench --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
find_package(benchmark REQUIRED)
add_executable(canopy_engine_bench engine_bench.cpp)
target_link_libraries(canopy_engine_bench PRIVATE canopy::engine benchmark::benchmark canopy::warnings)

# The compile-to-bundle benchmark (run on demand, not a test): see
# docs/performance.md for the method and the numbers.
add_executable(compile_bench compile_bench.cpp)
target_link_libraries(compile_bench PRIVATE canopy::lower canopy::engine canopy::transport fmt::fmt canopy::warnings)

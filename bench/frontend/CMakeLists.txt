# The front-end benchmark (run on demand, not a test): see
# docs/performance.md for the method and the numbers.
add_executable(frontend_bench frontend_bench.cpp program_generator.cpp antlr_baseline.cpp)
target_link_libraries(frontend_bench PRIVATE canopy::compiler canopy::grammar fmt::fmt canopy::warnings)

# canopy_secure_bench: an action round trip and discovery with DDS Security against the same
# without it, between two processes on loopback (docs/performance.md, "DDS Security"). Run on
# demand in a network namespace, never as a ctest test:
#   build/bench/security/canopy_secure_bench [--domain 220] [--n 1000] [--warmup 100] [--only K]
add_executable(canopy_secure_bench secure_bench.cpp)
target_link_libraries(canopy_secure_bench PRIVATE canopy::dds canopy::security canopy::engine
                                                  fmt::fmt canopy::warnings)

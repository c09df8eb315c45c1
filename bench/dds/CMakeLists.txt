# canopy_dds_bench: raw Fast DDS ping-pong vs. canopy's action round trip, plus the traffic an
# action costs, between two processes on loopback (the binary forks/execs itself as the peer).
# Run on demand, never as a ctest test; build in Release:
#   cmake -S . -B build-rel -DCMAKE_BUILD_TYPE=Release && cmake --build build-rel --target canopy_dds_bench
#   build-rel/bench/dds/canopy_dds_bench [--domain 200] [--n 2000] [--warmup 200] [--seconds 2]
#     [--goals-per-pair 8]   (a new client/server pair every 8 goals; see docs/performance.md)
add_executable(canopy_dds_bench dds_bench.cpp)
target_link_libraries(canopy_dds_bench PRIVATE canopy::dds canopy_dds_wire fmt::fmt canopy::warnings)

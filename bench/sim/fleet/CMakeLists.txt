# The simulated fleet's benchmark, on demand: `cmake --build BUILD --target bench_sim_fleet`
# runs canopy sim with 3, 30 and 100 robot agents (see fleet_bench.py).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_FOUND)
  add_custom_target(bench_sim_fleet
    COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/fleet_bench.py ${PROJECT_BINARY_DIR}
    DEPENDS canopy canopy_nav_sim
    USES_TERMINAL
    COMMENT "canopy sim with 3, 30 and 100 robot agents")
endif()

# canopy::sim — the simulated robot's world: maps (ROS map_server format), costmaps, OMPL global
# planning with an exact grid check, differential drive, battery, path following and scenarios
# (docs/simulator.md). It knows nothing of trees or DDS: the nav plugin (../nav) puts it behind
# std.nav's nodes, and ../telemetry publishes its state.

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(ompl REQUIRED)
find_package(Threads REQUIRED)

# OMPL's CMake file names boost -dev files libompl-dev does not install: link the library
# itself (docs/dependencies.md).
find_library(CANOPY_OMPL_LIBRARY ompl HINTS ${OMPL_LIBRARY_DIR} REQUIRED)
add_library(canopy_ompl INTERFACE)
target_include_directories(canopy_ompl SYSTEM INTERFACE ${OMPL_INCLUDE_DIRS})
target_link_libraries(canopy_ompl INTERFACE ${CANOPY_OMPL_LIBRARY})

add_library(canopy_sim STATIC
  src/battery.cpp
  src/costmap.cpp
  src/diagnostics.cpp
  src/diff_drive.cpp
  src/global_planner.cpp
  src/grid_path.cpp
  src/map_loader.cpp
  src/obstacle.cpp
  src/occupancy_grid.cpp
  src/path_follower.cpp
  src/robot_state.cpp
  src/scenario.cpp
  src/scenario_check.cpp
  src/simulator.cpp
  src/world.cpp)
add_library(canopy::sim ALIAS canopy_sim)
target_include_directories(canopy_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                      PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(canopy_sim
  PUBLIC Eigen3::Eigen Threads::Threads
  PRIVATE canopy_ompl yaml-cpp fmt::fmt canopy::format canopy::warnings)
target_compile_features(canopy_sim PUBLIC cxx_std_20)
set_target_properties(canopy_sim PROPERTIES POSITION_INDEPENDENT_CODE ON)

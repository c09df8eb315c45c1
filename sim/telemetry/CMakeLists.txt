# canopy::sim_telemetry — the simulated robots' state over Fast DDS: one keyed /sim_state topic
# in region partitions, on the agent's own participant (docs/simulator.md). The wire type is
# generated from idl/ by fastddsgen at build time.
include(CanopyFastDdsGen)
canopy_idl_library(canopy_sim_wire idl/sim_state.idl)

add_library(canopy_sim_telemetry STATIC src/telemetry.cpp)
add_library(canopy::sim_telemetry ALIAS canopy_sim_telemetry)
target_include_directories(canopy_sim_telemetry PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(canopy_sim_telemetry
  PUBLIC canopy::sim canopy::dds
  PRIVATE canopy_sim_wire fmt::fmt canopy::warnings)
target_compile_features(canopy_sim_telemetry PUBLIC cxx_std_20)
set_target_properties(canopy_sim_telemetry PROPERTIES POSITION_INDEPENDENT_CODE ON)

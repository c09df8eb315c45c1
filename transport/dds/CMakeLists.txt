# canopy::dds — the engine's action channels over Fast DDS 2.9 (docs/protocol.md). The wire types
# are generated from idl/ by fastddsgen at build time into the build tree.

include(CanopyFastDdsGen)
canopy_idl_library(canopy_dds_wire idl/canopy_action.idl idl/canopy_presence.idl idl/canopy_tree.idl)

# Shared, not static: the agent and the node plugins it loads must see one copy of it (one
# process participant, canopy/dds/process_participant.h).
add_library(canopy_dds SHARED
  src/participant.cpp
  src/presence.cpp
  src/action_endpoints.cpp
  src/qos.cpp
  src/wire_values.cpp
  src/tree_telemetry.cpp
  src/channel_observer.cpp
  src/fleet_security.cpp)
add_library(canopy::dds ALIAS canopy_dds)
target_include_directories(canopy_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                      PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(canopy_dds PUBLIC canopy::engine canopy::transport
                                  PRIVATE canopy_dds_wire canopy::security canopy::warnings)
target_compile_features(canopy_dds PUBLIC cxx_std_20)
set_target_properties(canopy_dds PROPERTIES POSITION_INDEPENDENT_CODE ON)

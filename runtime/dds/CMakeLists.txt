# canopy::dds — the runtime's action channels over Fast DDS 2.9 (docs/protocol.md). The wire types
# are generated from idl/ by fastddsgen at build time into the build tree.

find_package(fastcdr REQUIRED CONFIG)
find_package(fastrtps 2.9 REQUIRED CONFIG)
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(CANOPY_DDS_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(CANOPY_DDS_GEN_SOURCES
  ${CANOPY_DDS_GEN_DIR}/canopy_action.cxx
  ${CANOPY_DDS_GEN_DIR}/canopy_actionPubSubTypes.cxx)
add_custom_command(
  OUTPUT ${CANOPY_DDS_GEN_SOURCES}
         ${CANOPY_DDS_GEN_DIR}/canopy_action.h
         ${CANOPY_DDS_GEN_DIR}/canopy_actionPubSubTypes.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CANOPY_DDS_GEN_DIR}
  COMMAND ${FASTDDSGEN} -replace -d ${CANOPY_DDS_GEN_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/idl/canopy_action.idl
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/idl/canopy_action.idl
  COMMENT "fastddsgen canopy_action.idl"
  VERBATIM)

# The presence topic's types (presence.h), generated the same way.
list(APPEND CANOPY_DDS_GEN_SOURCES
  ${CANOPY_DDS_GEN_DIR}/canopy_presence.cxx
  ${CANOPY_DDS_GEN_DIR}/canopy_presencePubSubTypes.cxx)
add_custom_command(
  OUTPUT ${CANOPY_DDS_GEN_DIR}/canopy_presence.cxx
         ${CANOPY_DDS_GEN_DIR}/canopy_presencePubSubTypes.cxx
         ${CANOPY_DDS_GEN_DIR}/canopy_presence.h
         ${CANOPY_DDS_GEN_DIR}/canopy_presencePubSubTypes.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CANOPY_DDS_GEN_DIR}
  COMMAND ${FASTDDSGEN} -replace -d ${CANOPY_DDS_GEN_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/idl/canopy_presence.idl
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/idl/canopy_presence.idl
  COMMENT "fastddsgen canopy_presence.idl"
  VERBATIM)

# Generated code is not ours to make warning-free: its own target, compiled with -w.
add_library(canopy_dds_wire STATIC ${CANOPY_DDS_GEN_SOURCES})
target_include_directories(canopy_dds_wire SYSTEM PUBLIC ${CANOPY_DDS_GEN_DIR})
target_link_libraries(canopy_dds_wire PUBLIC fastrtps fastcdr)
target_compile_options(canopy_dds_wire PRIVATE -w)
set_target_properties(canopy_dds_wire PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(canopy_dds STATIC
  src/participant.cpp
  src/presence.cpp
  src/action_endpoints.cpp
  src/qos.cpp
  src/wire_values.cpp)
add_library(canopy::dds ALIAS canopy_dds)
target_include_directories(canopy_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                      PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(canopy_dds PUBLIC canopy::runtime PRIVATE canopy_dds_wire canopy::warnings)
target_compile_features(canopy_dds PUBLIC cxx_std_20)
set_target_properties(canopy_dds PROPERTIES POSITION_INDEPENDENT_CODE ON)

# canopy::engine — runs one host's tree: instantiation from a canopy::format TreeSpec,
# blackboard, expression evaluation, user nodes and their registry, the tick loop, the channel
# endpoints' interface, the robot directory and the transition log (docs/semantics.md). It never
# reads a bundle: it is handed a TreeSpec. Depends on canopy::format and fmt only.
#
# A shared library, so the program and the node plugins it dlopen()s share one node registry
# and one copy of every type's RTTI.

add_library(canopy_engine SHARED
  src/blackboard.cpp
  src/clock.cpp
  src/host_context.cpp
  src/registry.cpp
  src/remote_channel.cpp
  src/robot_directory.cpp
  src/tick_loop.cpp
  src/transition_log.cpp
  src/tree.cpp
  src/tree_view.cpp
  src/user_node.cpp
)
add_library(canopy::engine ALIAS canopy_engine)
target_include_directories(canopy_engine PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(canopy_engine
  PUBLIC canopy::format fmt::fmt
  PRIVATE nlohmann_json::nlohmann_json canopy::warnings ${CMAKE_DL_LIBS})
target_compile_features(canopy_engine PUBLIC cxx_std_20)
# As in canopy::format: no PLT between the engine's own functions on the tick path
# (docs/performance.md).
target_compile_options(canopy_engine PRIVATE -fno-semantic-interposition)

# Scripted leaves for the engine's own tests and the conformance suite; not installed.
add_library(canopy_engine_testing STATIC testing/src/scripted_nodes.cpp)
add_library(canopy::engine_testing ALIAS canopy_engine_testing)
target_include_directories(canopy_engine_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/testing/include)
target_link_libraries(canopy_engine_testing PUBLIC canopy::engine PRIVATE canopy::warnings)

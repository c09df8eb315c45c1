# canopy::runtime — the behavior-tree engine: tree specs, blackboard, expressions, user nodes,
# tick loop, remote channels and the transition log. Depends on fmt and nlohmann_json only.
#
# A shared library, so the program and the node plugins it dlopen()s share one node registry
# and one copy of every type's RTTI.

add_library(canopy_runtime SHARED
  src/blackboard.cpp
  src/bundle.cpp
  src/clock.cpp
  src/expression.cpp
  src/host_context.cpp
  src/node_kind.cpp
  src/registry.cpp
  src/remote_channel.cpp
  src/robot_directory.cpp
  src/status.cpp
  src/text_util.cpp
  src/transition_log.cpp
  src/tick_loop.cpp
  src/tree.cpp
  src/tree_format.cpp
  src/tree_spec.cpp
  src/tree_view.cpp
  src/user_node.cpp
  src/value.cpp
)
add_library(canopy::runtime ALIAS canopy_runtime)
target_include_directories(canopy_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(canopy_runtime
  PUBLIC fmt::fmt
  PRIVATE nlohmann_json::nlohmann_json canopy::warnings ${CMAKE_DL_LIBS})
target_compile_features(canopy_runtime PUBLIC cxx_std_20)
# A shared library's calls between its own functions would otherwise go through the PLT (ELF
# interposition), which blocks inlining on the tick path: measured 24 -> see
# docs/performance.md.
target_compile_options(canopy_runtime PRIVATE -fno-semantic-interposition)

# Scripted leaves for the engine's own tests and the conformance suite; not installed.
add_library(canopy_runtime_testing STATIC testing/src/scripted_nodes.cpp)
add_library(canopy::runtime_testing ALIAS canopy_runtime_testing)
target_include_directories(canopy_runtime_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/testing/include)
target_link_libraries(canopy_runtime_testing PUBLIC canopy::runtime PRIVATE canopy::warnings)

add_subdirectory(examples)

add_subdirectory(dds)
add_subdirectory(sim)

# `canopy agent`: one host of a bundle as its own process (docs/agents.md).
add_subdirectory(agent)

# `canopy sim`'s launcher: agent processes, progress view, run report.
add_subdirectory(sim_launcher)

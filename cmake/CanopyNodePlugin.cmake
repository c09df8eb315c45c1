# canopy_add_node_plugin — a robot's own C++ nodes as a plugin the agents load, and the node
# manifest the compiler checks programs against (docs/architecture.md, registry.h):
#
#   find_package(canopy 0.2 REQUIRED)
#   canopy_add_node_plugin(lift_nodes SOURCES lift_nodes.cpp [MANIFEST nodes.json])
#
# builds the MODULE `liblift_nodes.so` linking canopy::engine, and after every build of it runs
# `canopy nodes liblift_nodes.so -o nodes.json` (default: nodes.json in the current binary dir).
# The manifest's path is the target's CANOPY_NODE_MANIFEST property:
#
#   canopy check --nodes $<TARGET_PROPERTY:lift_nodes,CANOPY_NODE_MANIFEST> prog.task
#   canopy sim prog.task --nodes ... --plugin $<TARGET_FILE:lift_nodes>
#
# (the program first: --nodes and --plugin each take several values).
function(canopy_add_node_plugin name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "MANIFEST" "SOURCES")
  if(NOT arg_SOURCES)
    message(FATAL_ERROR "canopy_add_node_plugin(${name}): no SOURCES")
  endif()
  if(arg_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "canopy_add_node_plugin(${name}): unknown arguments ${arg_UNPARSED_ARGUMENTS}")
  endif()
  set(manifest ${arg_MANIFEST})
  if(NOT manifest)
    set(manifest nodes.json)
  endif()
  cmake_path(ABSOLUTE_PATH manifest BASE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

  # The agent dlopen()s the plugin into a process that already has libcanopy_engine: the plugin
  # must link it (one registry, one copy of every type's RTTI), and every other symbol must be
  # defined at link time (-z defs), so a missing one fails the build instead of the robot's start.
  add_library(${name} MODULE ${arg_SOURCES})
  target_link_libraries(${name} PRIVATE canopy::engine)
  target_link_options(${name} PRIVATE LINKER:-z,defs)
  set_target_properties(${name} PROPERTIES CANOPY_NODE_MANIFEST ${manifest})

  add_custom_command(
    OUTPUT ${manifest}
    COMMAND canopy::canopy nodes $<TARGET_FILE:${name}> -o ${manifest}
    DEPENDS ${name}
    COMMENT "Writing the node manifest of ${name}"
    VERBATIM)
  add_custom_target(${name}_manifest ALL DEPENDS ${manifest})
endfunction()

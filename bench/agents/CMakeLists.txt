# agents_bench: whole `canopy agent` processes, run on demand (docs/performance.md, "Agents").
# It drives the agents tests' node plugin, so it needs the tests built.
if(NOT TARGET canopy_agents_work_nodes)
  return()
endif()
add_executable(agents_bench agents_bench.cpp)
target_link_libraries(agents_bench PRIVATE fmt::fmt canopy::warnings)
target_compile_definitions(agents_bench PRIVATE
  CANOPY_BIN="$<TARGET_FILE:canopy>"
  CANOPY_WORK_NODES="$<TARGET_FILE:canopy_agents_work_nodes>")
add_dependencies(agents_bench canopy canopy_agents_work_nodes)

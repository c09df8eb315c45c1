# The conformance suite: every node kind ticked on a mock clock against an expected
# tick-by-tick trace of every node (see conformance_runner.cpp for the file formats).
# One ctest test per case, label "conformance". Regenerate a trace after a deliberate change
# with: canopy_conformance --update cases/NAME.tree   (never in CI).

add_executable(canopy_conformance conformance_runner.cpp)
target_link_libraries(canopy_conformance PRIVATE
  canopy::lower canopy::engine canopy::engine_testing fmt::fmt canopy::warnings)

file(GLOB conformance_cases CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cases/*.tree)
foreach(case_file IN LISTS conformance_cases)
  get_filename_component(case_name ${case_file} NAME_WE)
  add_test(NAME conformance.${case_name} COMMAND canopy_conformance ${case_file})
  set_tests_properties(conformance.${case_name} PROPERTIES LABELS conformance)
endforeach()

# The same behaviours as .task programs compiled through the front end and the lowering (scripted
# leaves declared by engine/testing's node manifest); each is checked against NAME.trace, or
# NAME.task.trace where the lowered tree names a node differently (an if's condition).
file(GLOB conformance_programs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cases/*.task)
foreach(case_file IN LISTS conformance_programs)
  get_filename_component(case_name ${case_file} NAME_WE)
  add_test(NAME conformance.task.${case_name} COMMAND canopy_conformance ${case_file})
  set_tests_properties(conformance.task.${case_name} PROPERTIES LABELS conformance)
endforeach()

# The same programs through the command line: `canopy check --nodes` with the manifest.
add_test(NAME conformance.task.canopy_check
  COMMAND sh -c "\"$1\" --write-manifest \"$3/scripted_nodes.json\" && for f in \"$4\"/*.task; do \"$2\" check --nodes \"$3/scripted_nodes.json\" \"$f\" || exit 1; done"
          sh $<TARGET_FILE:canopy_conformance> $<TARGET_FILE:canopy> ${CMAKE_CURRENT_BINARY_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR}/cases)
set_tests_properties(conformance.task.canopy_check PROPERTIES LABELS conformance)

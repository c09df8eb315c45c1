# A worked example of user nodes: a plugin, the manifest `canopy nodes` writes
# from it, and a program checked against that manifest.
add_library(warehouse_nodes MODULE warehouse_nodes.cpp)
target_link_libraries(warehouse_nodes PRIVATE canopy::engine canopy::warnings)

if(CANOPY_TESTS)
  set(manifest ${CMAKE_CURRENT_BINARY_DIR}/nodes.json)
  set(program ${CMAKE_CURRENT_SOURCE_DIR}/programs/warehouse.task)
  add_test(NAME user-nodes/manifest
           COMMAND $<TARGET_FILE:canopy> nodes $<TARGET_FILE:warehouse_nodes> -o ${manifest})
  set_tests_properties(user-nodes/manifest PROPERTIES FIXTURES_SETUP user_nodes_manifest)
  # Checked against the manifest, the program is clean.
  add_test(NAME user-nodes/check
           COMMAND $<TARGET_FILE:canopy> check --color=never --nodes ${manifest} ${program})
  # Without it, the nodes are unknown: the manifest is what declares them.
  add_test(NAME user-nodes/check-without-manifest
           COMMAND $<TARGET_FILE:canopy> check --color=never ${program})
  set_tests_properties(user-nodes/check-without-manifest PROPERTIES
                       PASS_REGULAR_EXPRESSION "error\\[E0100\\]: unknown name `ShelfHasItems`")
  # A call that breaks the manifest's types is caught like a library call.
  add_test(NAME user-nodes/wrong-port-type
           COMMAND sh -c "printf 'fleet { planner tpu; robot type Picker; robot p1: Picker; }\\ntree main() { p1.PickItems(count = \"three\"); }\\n' > bad.task && $<TARGET_FILE:canopy> check --color=never --nodes ${manifest} bad.task"
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(user-nodes/wrong-port-type PROPERTIES
                       PASS_REGULAR_EXPRESSION "error\\[E0200\\]: expected `int`, found `string`")
  set_tests_properties(user-nodes/check user-nodes/wrong-port-type PROPERTIES
                       FIXTURES_REQUIRED user_nodes_manifest)
  set_tests_properties(user-nodes/manifest user-nodes/check user-nodes/check-without-manifest
                       user-nodes/wrong-port-type PROPERTIES LABELS "examples")
endif()

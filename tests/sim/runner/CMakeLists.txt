# `canopy test` (ctest label `test`): every example's tests pass; the reports of two runs are
# the same bytes; a false expectation fails with its message; bad test files exit 2 with
# file:line:col and a suggestion. Everything runs in process, on virtual time: no DDS.
foreach(case examples identical seed broken bad-robot bad-time bad-undecidable bad-keys bad-events bad-yaml)
  add_test(NAME canopy-test/${case}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check.sh $<TARGET_FILE:canopy> ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/${case} ${case} $<TARGET_FILE:warehouse_nodes>)
  set_tests_properties(canopy-test/${case} PROPERTIES LABELS "test" TIMEOUT 120)
endforeach()

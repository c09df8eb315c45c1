# `canopy test` (ctest label `test`): every example's tests pass; the reports of two runs are
# the same bytes; a false expectation fails with its message; bad test files exit 2 with
# file:line:col and a suggestion. Everything runs in process, on virtual time: no DDS.
foreach(case examples identical seed broken bad-robot bad-time bad-undecidable bad-keys bad-events bad-network bad-yaml)
  add_test(NAME canopy-test/${case}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check.sh $<TARGET_FILE:canopy> ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/${case} ${case} $<TARGET_FILE:warehouse_nodes>)
  set_tests_properties(canopy-test/${case} PROPERTIES LABELS "test" TIMEOUT 120)
endforeach()

# The soak's short version (bench/sim/soak/soak.py, issue 17 §5): 30 robots for 4 simulated
# minutes with the soak's fault mix (power cycles, loss bursts, a planner restart), seeded.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME canopy-test/soak-short
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/bench/sim/soak/soak.py
                   ${CMAKE_BINARY_DIR} --robots 30 --minutes 4 --seed 1
                   --work ${CMAKE_CURRENT_BINARY_DIR}/soak-short)
  set_tests_properties(canopy-test/soak-short PROPERTIES LABELS "test" TIMEOUT 120)
endif()

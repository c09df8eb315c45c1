# The differential test (docs/semantics.md, "Split equivalence"): random programs run unsplit
# in one engine and split across hosts joined by in-process channels on one mock clock.
add_executable(canopy_differential
  differential_main.cpp differential.cpp program_generator.cpp)
target_link_libraries(canopy_differential PRIVATE
  canopy::backend canopy::runtime canopy::runtime_testing fmt::fmt canopy::warnings)

add_test(NAME differential.in_process COMMAND canopy_differential --first 1 --count 1000)
set_tests_properties(differential.in_process PROPERTIES LABELS differential TIMEOUT 120)

# Shapes the split gets wrong today (README.md). They fail until the bug is fixed; label
# "known-bug", so `ctest -L differential` stays about what is promised.
foreach(shape remote-skipped shared-robots unwritten-outputs)
  add_test(NAME differential.known_bug.${shape}
    COMMAND canopy_differential --first 1 --count 1000 --${shape})
  set_tests_properties(differential.known_bug.${shape} PROPERTIES LABELS known-bug TIMEOUT 120)
endforeach()
add_test(NAME differential.known_bug.aliased-arguments
  COMMAND canopy_differential --seed 121 --aliased-arguments)
set_tests_properties(differential.known_bug.aliased-arguments PROPERTIES LABELS known-bug)
add_test(NAME differential.known_bug.state-write-back
  COMMAND canopy_differential --first 1 --count 200 --compare-variables)
set_tests_properties(differential.known_bug.state-write-back PROPERTIES LABELS known-bug)
foreach(program root_call_with_expression negated_call_condition)
  add_test(NAME differential.known_bug.${program}
    COMMAND canopy compile ${CMAKE_CURRENT_SOURCE_DIR}/known_bugs/${program}.task
            -o ${CMAKE_CURRENT_BINARY_DIR}/known_bugs/${program})
  set_tests_properties(differential.known_bug.${program} PROPERTIES LABELS known-bug)
endforeach()
add_test(NAME differential.known_bug.robot_tick_setting
  COMMAND sh -c "$<TARGET_FILE:canopy> compile ${CMAKE_CURRENT_SOURCE_DIR}/known_bugs/robot_tick_setting.task -o ${CMAKE_CURRENT_BINARY_DIR}/known_bugs/robot_tick_setting && grep -q '\"tick_ns\": 30000000' ${CMAKE_CURRENT_BINARY_DIR}/known_bugs/robot_tick_setting/manifest.json")
set_tests_properties(differential.known_bug.robot_tick_setting PROPERTIES LABELS known-bug)

add_executable(differential_canonical_test canonical_test.cpp differential.cpp)
target_link_libraries(differential_canonical_test PRIVATE
  canopy::backend canopy::runtime canopy::runtime_testing fmt::fmt GTest::gtest_main
  canopy::warnings)
gtest_discover_tests(differential_canonical_test PROPERTIES LABELS "differential;unit")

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

# A smaller sample over real DDS between processes: planner and robot `canopy agent`s on
# loopback, compared through the transition logs they write (labels differential and dds;
# domain ids 160-161).
add_library(canopy_differential_scripted_nodes MODULE
  scripted_plugin.cpp ${PROJECT_SOURCE_DIR}/runtime/testing/src/scripted_nodes.cpp)
target_include_directories(canopy_differential_scripted_nodes PRIVATE
  ${PROJECT_SOURCE_DIR}/runtime/testing/include)
target_link_libraries(canopy_differential_scripted_nodes PRIVATE
  canopy::runtime fmt::fmt canopy::warnings)

add_executable(canopy_differential_dds dds_sample_main.cpp differential.cpp program_generator.cpp)
target_link_libraries(canopy_differential_dds PRIVATE
  canopy::backend canopy::runtime canopy::runtime_testing fmt::fmt canopy::warnings)
add_dependencies(canopy_differential_dds canopy canopy_differential_scripted_nodes)
foreach(part 1 2)
  math(EXPR domain "159 + ${part}")
  math(EXPR first "1 + (${part} - 1) * 100")
  add_test(NAME differential.dds.${part}
    COMMAND canopy_differential_dds --canopy $<TARGET_FILE:canopy>
            --plugin $<TARGET_FILE:canopy_differential_scripted_nodes>
            --domain ${domain} --first ${first} --count 10)
  set_tests_properties(differential.dds.${part} PROPERTIES LABELS "differential;dds" TIMEOUT 180)
endforeach()

add_executable(differential_canonical_test canonical_test.cpp differential.cpp)
target_link_libraries(differential_canonical_test PRIVATE
  canopy::backend canopy::runtime canopy::runtime_testing fmt::fmt GTest::gtest_main
  canopy::warnings)
gtest_discover_tests(differential_canonical_test PROPERTIES LABELS "differential;unit")

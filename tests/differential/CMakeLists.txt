# The differential test (docs/semantics.md, "Split equivalence"): random programs run unsplit
# in one engine and split across hosts joined by in-process channels on one mock clock.
add_executable(canopy_differential
  differential_main.cpp differential.cpp program_generator.cpp)
target_link_libraries(canopy_differential PRIVATE
  canopy::lower canopy::engine canopy::engine_testing canopy::transport fmt::fmt canopy::warnings)

# Every shape the generator knows: robots shared by parallel branches, templates that leave
# outputs unwritten, inputs aliased with outputs, and the planner variables' final values.
add_test(NAME differential.in_process
  COMMAND canopy_differential --first 1 --count 1000
          --shared-robots --unwritten-outputs --aliased-arguments --compare-variables)
set_tests_properties(differential.in_process PROPERTIES LABELS differential TIMEOUT 120)
# Remote subtrees that return SKIPPED, with every other shape: template bodies that are
# skipped, called with computed arguments.
add_test(NAME differential.remote_skipped
  COMMAND canopy_differential --first 1 --count 1000 --remote-skipped
          --shared-robots --unwritten-outputs --aliased-arguments --compare-variables)
set_tests_properties(differential.remote_skipped PROPERTIES LABELS differential TIMEOUT 120)

# Array values (templates with `xs: int[], out ys: int[]`, planner arrays, whole-array checks
# and assignments) with every other shape.
add_test(NAME differential.array_arguments
  COMMAND canopy_differential --first 1 --count 1000 --array-arguments
          --shared-robots --unwritten-outputs --aliased-arguments --compare-variables)
set_tests_properties(differential.array_arguments PROPERTIES LABELS differential TIMEOUT 120)

# Regressions: each of these once changed a program's meaning or stopped it compiling
# (README.md, "Fixed").
# Unsplit, an array `in` argument shared the variable its `out` argument wrote (seed 664).
add_test(NAME differential.regression.array-aliased-arguments
  COMMAND canopy_differential --seed 664 --array-arguments --aliased-arguments)
set_tests_properties(differential.regression.array-aliased-arguments PROPERTIES
  LABELS differential)
add_test(NAME differential.regression.aliased-arguments
  COMMAND canopy_differential --seed 121 --aliased-arguments)
set_tests_properties(differential.regression.aliased-arguments PROPERTIES LABELS differential)
# A skipped template body called with a computed argument: SUCCESS unsplit (the argument
# Script in front of it), SKIPPED split; 948 is a body that runs before it is skipped.
add_test(NAME differential.regression.skipped-call-computed-arguments
  COMMAND canopy_differential --seed 879 --remote-skipped --unwritten-outputs)
add_test(NAME differential.regression.skipped-call-computed-arguments-running
  COMMAND canopy_differential --seed 948 --remote-skipped --shared-robots --unwritten-outputs
          --aliased-arguments --compare-variables)
set_tests_properties(differential.regression.skipped-call-computed-arguments
  differential.regression.skipped-call-computed-arguments-running PROPERTIES LABELS differential)
# Found by long runs and fixed in the runtime: a Skipped reply without the state an earlier goal
# wrote (1515), and a sequence that forgot its children were all skipped once a remote one had
# been RUNNING first (19073).
foreach(seed 1515 19073)
  add_test(NAME differential.regression.skipped-reply-${seed}
    COMMAND canopy_differential --seed ${seed} --remote-skipped --shared-robots
            --unwritten-outputs --aliased-arguments --compare-variables)
  set_tests_properties(differential.regression.skipped-reply-${seed} PROPERTIES
    LABELS differential)
endforeach()
foreach(program root_call_with_expression negated_call_condition)
  add_test(NAME differential.regression.${program}
    COMMAND canopy compile ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${program}.task
            -o ${CMAKE_CURRENT_BINARY_DIR}/regressions/${program})
  set_tests_properties(differential.regression.${program} PROPERTIES LABELS differential)
endforeach()
add_test(NAME differential.regression.robot_tick_setting
  COMMAND sh -c "$<TARGET_FILE:canopy> compile ${CMAKE_CURRENT_SOURCE_DIR}/regressions/robot_tick_setting.task -o ${CMAKE_CURRENT_BINARY_DIR}/regressions/robot_tick_setting && grep -q '\"tick_ns\": 30000000' ${CMAKE_CURRENT_BINARY_DIR}/regressions/robot_tick_setting/manifest.json")
set_tests_properties(differential.regression.robot_tick_setting PROPERTIES LABELS differential)

# A smaller sample over real DDS between processes: planner and robot `canopy agent`s on
# loopback, compared through the transition logs they write (labels differential and dds;
# domain ids 160-161).
add_library(canopy_differential_scripted_nodes MODULE
  scripted_plugin.cpp ${PROJECT_SOURCE_DIR}/engine/testing/src/scripted_nodes.cpp)
target_include_directories(canopy_differential_scripted_nodes PRIVATE
  ${PROJECT_SOURCE_DIR}/engine/testing/include)
target_link_libraries(canopy_differential_scripted_nodes PRIVATE
  canopy::engine fmt::fmt canopy::warnings)

add_executable(canopy_differential_dds dds_sample_main.cpp differential.cpp program_generator.cpp)
target_link_libraries(canopy_differential_dds PRIVATE
  canopy::lower canopy::engine canopy::engine_testing canopy::transport fmt::fmt canopy::warnings)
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
# The robots of each case in one agent process (canopy agent --hosts): the same equivalence.
add_test(NAME differential.dds.shared
  COMMAND canopy_differential_dds --canopy $<TARGET_FILE:canopy>
          --plugin $<TARGET_FILE:canopy_differential_scripted_nodes>
          --domain 162 --first 201 --count 10 --robots-per-process shared)
set_tests_properties(differential.dds.shared PROPERTIES LABELS "differential;dds" TIMEOUT 180)

add_executable(differential_canonical_test canonical_test.cpp differential.cpp)
target_link_libraries(differential_canonical_test PRIVATE
  canopy::lower canopy::engine canopy::engine_testing canopy::transport fmt::fmt GTest::gtest_main
  canopy::warnings)
gtest_discover_tests(differential_canonical_test PROPERTIES LABELS "differential;unit")

# Calls with computed arguments, lowered on the caller's host and split (lowering_test.cpp).
add_executable(differential_lowering_test lowering_test.cpp differential.cpp)
target_link_libraries(differential_lowering_test PRIVATE
  canopy::lower canopy::engine canopy::engine_testing canopy::transport fmt::fmt GTest::gtest_main
  canopy::warnings)
gtest_discover_tests(differential_lowering_test PROPERTIES LABELS "differential;unit")

# The differential test (docs/semantics.md, "Split equivalence"): random programs run unsplit
# in one engine and split across hosts joined by in-process channels on one mock clock.
add_executable(canopy_differential
  differential_main.cpp differential.cpp program_generator.cpp)
target_link_libraries(canopy_differential PRIVATE
  canopy::backend canopy::runtime canopy::runtime_testing fmt::fmt canopy::warnings)

add_test(NAME differential.in_process COMMAND canopy_differential --first 1 --count 1000)
set_tests_properties(differential.in_process PROPERTIES LABELS differential TIMEOUT 120)

# `canopy sim` end to end (ctest label `sim`): the launcher's parts, then the paper's experiment
# with real agent processes over DDS (domains 180-199), faster than real time.
find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(sim_launcher_test launcher_test.cpp)
target_link_libraries(sim_launcher_test PRIVATE canopy::sim_launcher nlohmann_json::nlohmann_json
                                                GTest::gtest_main canopy::warnings)
gtest_discover_tests(sim_launcher_test PROPERTIES LABELS "sim" TIMEOUT 60)

# The experiment runs agents of the `canopy` binary with the simulator plugin beside it.
add_executable(sim_e2e_test sim_e2e_test.cpp)
target_link_libraries(sim_e2e_test PRIVATE canopy::engine nlohmann_json::nlohmann_json
                                           GTest::gtest_main canopy::warnings)
target_compile_definitions(sim_e2e_test PRIVATE CANOPY_BIN="$<TARGET_FILE:canopy>"
                                                CANOPY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(sim_e2e_test canopy)
if(TARGET canopy_nav_sim)
  add_dependencies(sim_e2e_test canopy_nav_sim)
endif()
# Each test runs four agents: one at a time, so they have the machine's two cores.
gtest_discover_tests(sim_e2e_test PROPERTIES LABELS "sim" TIMEOUT 200 RUN_SERIAL TRUE)

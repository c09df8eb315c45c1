# `canopy monitor` (ctest label `monitor`, docs/monitor.md): tree telemetry and the channel
# observer over real DDS (domains 221-223 and 230-232; DdsParticipant refuses ids above 232),
# the server against hostile clients, and the page in headless Chromium during a simulated
# patrol, over its report, and with joining robots' `for each` instances.
add_executable(monitor_telemetry_test telemetry_test.cpp)
target_include_directories(monitor_telemetry_test PRIVATE ${PROJECT_SOURCE_DIR}/agent/src)
target_link_libraries(monitor_telemetry_test PRIVATE canopy::agent canopy::dds canopy::engine
                                                     GTest::gtest_main canopy::warnings)
gtest_discover_tests(monitor_telemetry_test PROPERTIES LABELS monitor TIMEOUT 60
                     DISCOVERY_TIMEOUT 30)

add_executable(monitor_live_state_test live_state_test.cpp)
target_link_libraries(monitor_live_state_test PRIVATE canopy::monitor GTest::gtest_main
                                                      canopy::warnings)
gtest_discover_tests(monitor_live_state_test PROPERTIES LABELS monitor TIMEOUT 30
                     DISCOVERY_TIMEOUT 30)

# Each node's source line, from the bundle's copy of the program (no DDS).
add_executable(monitor_fleet_description_test fleet_description_test.cpp)
target_link_libraries(monitor_fleet_description_test PRIVATE canopy::monitor canopy::lower
                                                             GTest::gtest_main canopy::warnings)
target_compile_definitions(monitor_fleet_description_test
                           PRIVATE CANOPY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(monitor_fleet_description_test PROPERTIES LABELS monitor TIMEOUT 30
                     DISCOVERY_TIMEOUT 30)

# Hostile clients against the server (raw sockets in Python; no DDS).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_executable(monitor_test_server test_server.cpp)
target_link_libraries(monitor_test_server PRIVATE canopy::monitor canopy::warnings)
add_test(NAME monitor/hostile_clients
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/hostile_test.py
                 $<TARGET_FILE:monitor_test_server>)
set_tests_properties(monitor/hostile_clients PROPERTIES LABELS monitor TIMEOUT 120)

# The page in headless Chromium (Debian's chromium, setup.sh): live during a simulated patrol
# (domain 230), then over its report against `canopy trace --at`, then live `for each` instances
# of programs/shuttle.task's joining robots (domain 222). Screenshots are artefacts in the build
# tree (monitor-artifacts/).
add_test(NAME monitor/browser
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/browser_test.py
                 $<TARGET_FILE:canopy> ${PROJECT_SOURCE_DIR}
                 ${PROJECT_BINARY_DIR}/monitor-artifacts 230 222)
set_tests_properties(monitor/browser PROPERTIES LABELS monitor TIMEOUT 300 RUN_SERIAL TRUE
                                                SKIP_RETURN_CODE 77)

# `canopy monitor` (ctest label `monitor`, docs/monitor.md): tree telemetry and the channel
# observer over real DDS (domains 230-232), the server against hostile clients, and the page in
# headless Chromium during a simulated patrol and over its report.
add_executable(monitor_telemetry_test telemetry_test.cpp)
target_include_directories(monitor_telemetry_test PRIVATE ${PROJECT_SOURCE_DIR}/agent/src)
target_link_libraries(monitor_telemetry_test PRIVATE canopy::agent canopy::dds canopy::engine
                                                     GTest::gtest_main canopy::warnings)
gtest_discover_tests(monitor_telemetry_test PROPERTIES LABELS monitor TIMEOUT 60
                     DISCOVERY_TIMEOUT 30)

add_executable(frontend_unit_test diagnostics_render_test.cpp source_test.cpp sema_test.cpp)
target_link_libraries(frontend_unit_test PRIVATE canopy::compiler GTest::gtest_main canopy::warnings
                      nlohmann_json::nlohmann_json)
gtest_discover_tests(frontend_unit_test PROPERTIES LABELS "unit")

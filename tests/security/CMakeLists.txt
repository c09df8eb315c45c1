# DDS Security (label security): the keys directory, the derived governance and permissions
# (golden files in golden/; CANOPY_UPDATE_GOLDEN=1 rewrites them), the agent's start checks, and
# secured `canopy agent` processes against attacking participants over loopback DDS. Domain ids
# 210-219 (the benchmark, bench/security, uses 220).

find_package(OpenSSL REQUIRED)
add_executable(canopy_security_tests keys_test.cpp policy_test.cpp startup_check_test.cpp)
target_link_libraries(canopy_security_tests PRIVATE canopy::security GTest::gtest_main
                                                    OpenSSL::Crypto canopy::warnings)
target_compile_definitions(canopy_security_tests PRIVATE
  CANOPY_SECURITY_GOLDEN="${CMAKE_CURRENT_SOURCE_DIR}/golden")
gtest_discover_tests(canopy_security_tests PROPERTIES LABELS "security" TIMEOUT 60
                     DISCOVERY_TIMEOUT 30)

add_executable(canopy_security_agents_tests secure_agents_test.cpp)
target_include_directories(canopy_security_agents_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/agent)
target_link_libraries(canopy_security_agents_tests PRIVATE canopy::security canopy::dds
                                                           canopy::format GTest::gtest_main
                                                           canopy::warnings)
target_compile_definitions(canopy_security_agents_tests PRIVATE
  CANOPY_BIN="$<TARGET_FILE:canopy>"
  CANOPY_WORK_NODES="$<TARGET_FILE:canopy_agents_work_nodes>"
  CANOPY_SECURITY_PROGRAMS="${CMAKE_CURRENT_SOURCE_DIR}/programs")
add_dependencies(canopy_security_agents_tests canopy canopy_agents_work_nodes)
gtest_discover_tests(canopy_security_agents_tests PROPERTIES LABELS "security;dds" TIMEOUT 120
                     DISCOVERY_TIMEOUT 30)

# Protocol tests of canopy::dds over real DDS (label dds, one domain id per test) and of the same
# protocol on the in-process channel (label unit).

add_executable(canopy_dds_peer peer_main.cpp)
target_link_libraries(canopy_dds_peer PRIVATE canopy::dds canopy::runtime_testing canopy::warnings)

add_executable(canopy_dds_tests dds_protocol_test.cpp)
target_link_libraries(canopy_dds_tests PRIVATE
  canopy::dds canopy_dds_wire canopy::runtime_testing GTest::gtest_main canopy::warnings)
target_compile_definitions(canopy_dds_tests PRIVATE
  CANOPY_DDS_PEER="$<TARGET_FILE:canopy_dds_peer>")
add_dependencies(canopy_dds_tests canopy_dds_peer)
gtest_discover_tests(canopy_dds_tests PROPERTIES LABELS dds TIMEOUT 60 DISCOVERY_TIMEOUT 30)

add_executable(canopy_channel_protocol_tests in_process_protocol_test.cpp)
target_link_libraries(canopy_channel_protocol_tests PRIVATE
  canopy::runtime canopy::runtime_testing GTest::gtest_main canopy::warnings)
gtest_discover_tests(canopy_channel_protocol_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)

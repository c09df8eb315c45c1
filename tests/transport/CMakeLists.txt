# Protocol tests of canopy::dds over real DDS (label dds, one domain id per test) and of the same
# protocol on the in-process channel (label unit).

add_executable(canopy_dds_peer peer_main.cpp)
target_link_libraries(canopy_dds_peer PRIVATE canopy::dds canopy::engine_testing canopy::warnings)

add_executable(canopy_dds_tests dds_protocol_test.cpp)
target_link_libraries(canopy_dds_tests PRIVATE
  canopy::dds canopy_dds_wire canopy::engine_testing GTest::gtest_main canopy::warnings)
target_compile_definitions(canopy_dds_tests PRIVATE
  CANOPY_DDS_PEER="$<TARGET_FILE:canopy_dds_peer>")
# The program `fastdds discovery` runs (Debian's fastdds-tools); its test is skipped without it.
find_program(CANOPY_FAST_DISCOVERY_SERVER_PROGRAM fast-discovery-server)
if(CANOPY_FAST_DISCOVERY_SERVER_PROGRAM)
  target_compile_definitions(canopy_dds_tests PRIVATE
    CANOPY_FAST_DISCOVERY_SERVER="${CANOPY_FAST_DISCOVERY_SERVER_PROGRAM}")
endif()
add_dependencies(canopy_dds_tests canopy_dds_peer)
gtest_discover_tests(canopy_dds_tests PROPERTIES LABELS dds TIMEOUT 60 DISCOVERY_TIMEOUT 30)

# The protocol over a lossy network: the test UDPv4 transport drops 0, 10, 30 and 100 % of every
# message (domains 121-124).
add_executable(canopy_lossy_network_tests lossy_network_test.cpp)
target_link_libraries(canopy_lossy_network_tests PRIVATE
  canopy::dds canopy::engine_testing fastrtps fmt::fmt GTest::gtest_main canopy::warnings)
gtest_discover_tests(canopy_lossy_network_tests PROPERTIES LABELS dds TIMEOUT 120
                     DISCOVERY_TIMEOUT 30)

# Samples far larger than the 512 B payload canopy's types start with (domain 155).
add_executable(canopy_dds_payload_tests dds_payload_test.cpp)
target_link_libraries(canopy_dds_payload_tests PRIVATE
  canopy::dds canopy::engine fastrtps GTest::gtest_main canopy::warnings)
gtest_discover_tests(canopy_dds_payload_tests PROPERTIES LABELS dds TIMEOUT 60
                     DISCOVERY_TIMEOUT 30)

add_executable(canopy_channel_protocol_tests in_process_protocol_test.cpp)
target_link_libraries(canopy_channel_protocol_tests PRIVATE
  canopy::engine canopy::engine_testing canopy::transport GTest::gtest_main canopy::warnings)
gtest_discover_tests(canopy_channel_protocol_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)

# The same protocol across two network namespaces joined by a veth pair (needs root: skipped
# with a message where namespaces are not permitted).
add_test(NAME DdsNetns.ActionRoundTripAcrossTwoNamespaces
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/netns_round_trip.sh $<TARGET_FILE:canopy_dds_peer> 118)
set_tests_properties(DdsNetns.ActionRoundTripAcrossTwoNamespaces PROPERTIES
  LABELS dds SKIP_RETURN_CODE 77 TIMEOUT 90)

# The patrol over DDS at 30% loss (bench/faults/loss_patrol.py --check): canopy sim's agents on
# the lossy test transport in a network namespace of the test's own (domain 193) complete two
# laps with no goal lost or run twice, and no collision (the simulator's telemetry, the world's
# physics, is not on the lossy link: docs/simulator.md, "Network").
# Needs root (skipped where not permitted).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME LossyPatrol.TwoLapsAt30PercentLoss
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/bench/faults/loss_patrol.py
                   ${CMAKE_BINARY_DIR} --loss 30 --runs 1 --laps 2 --domain 193 --check)
  set_tests_properties(LossyPatrol.TwoLapsAt30PercentLoss PROPERTIES
    LABELS dds SKIP_RETURN_CODE 77 TIMEOUT 120)
endif()

# The in-process channel on a lossy link (canopy test's loss bursts) and a restarted server.
add_executable(canopy_channel_link_tests channel_link_test.cpp)
target_link_libraries(canopy_channel_link_tests PRIVATE canopy::transport GTest::gtest_main
                                                        canopy::warnings)
gtest_discover_tests(canopy_channel_link_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)

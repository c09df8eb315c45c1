# canopy::monitor — `canopy monitor`: the web page of a running fleet or a finished run
# (docs/monitor.md). Boost.Beast serves the page (embedded from web/) and its WebSocket.
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)

file(GLOB monitor_page CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/web/*)
set(embedded ${CMAKE_CURRENT_BINARY_DIR}/page_files.cpp)
add_custom_command(
  OUTPUT ${embedded}
  COMMAND ${CMAKE_COMMAND} -DOUT=${embedded} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/web
          "-DFILES=${monitor_page}" -P ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  DEPENDS ${monitor_page} ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  COMMENT "Embedding the monitor's page"
  VERBATIM)

add_library(canopy_monitor STATIC
  src/web_server.cpp
  src/fleet_description.cpp
  src/report_view.cpp
  src/live_state.cpp
  src/live_monitor.cpp
  ${embedded})
add_library(canopy::monitor ALIAS canopy_monitor)
target_include_directories(canopy_monitor PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(canopy_monitor
  PUBLIC canopy::engine canopy::format canopy::sim canopy::dds nlohmann_json::nlohmann_json
  PRIVATE canopy::agent canopy::sim_launcher canopy::sim_telemetry Boost::headers Threads::Threads fmt::fmt canopy::warnings)
target_compile_features(canopy_monitor PUBLIC cxx_std_20)

# canopy::agent — one host of a bundle as its own process over Fast DDS (`canopy agent`,
# docs/agents.md): options and config file, presence checks, the tick loop and clean shutdown.

add_library(canopy_agent STATIC
  src/agent.cpp
  src/agent_options.cpp
  src/command_line.cpp
  src/json_config.cpp
  src/bundle_identity.cpp
  src/shutdown_signal.cpp
  src/supervised_client.cpp
  src/tree_publisher.cpp)
add_library(canopy::agent ALIAS canopy_agent)
target_include_directories(canopy_agent PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                        PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
find_package(Threads REQUIRED)
target_link_libraries(canopy_agent
  PUBLIC canopy::engine canopy::dds
  PRIVATE nlohmann_json::nlohmann_json Threads::Threads canopy::warnings)
target_compile_features(canopy_agent PUBLIC cxx_std_20)
target_link_libraries(canopy_agent PUBLIC CLI11::CLI11)

# canopy-agent: the program a robot runs.
add_executable(canopy-agent src/main.cpp)
target_link_libraries(canopy-agent PRIVATE canopy::agent canopy::version canopy::warnings)

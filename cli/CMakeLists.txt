# The `canopy` program: one binary, one subcommand per step of the workflow.
add_executable(canopy main.cpp front_end_commands.cpp fmt_command.cpp runtime_commands.cpp
  agent_command.cpp bundle_build.cpp sim_command.cpp test_command.cpp keys_command.cpp
  monitor_command.cpp)
target_link_libraries(canopy PRIVATE canopy::compiler canopy::lower canopy::engine canopy::agent
  canopy::sim_launcher canopy::sim_runner canopy::monitor canopy::security canopy::version CLI11::CLI11
  canopy::warnings)

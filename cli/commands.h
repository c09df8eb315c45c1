#pragma once
/// The subcommands of `canopy`. Each registers its options on the CLI11 app
/// and returns the function that runs it; the function returns the exit
/// status: 0 success, 1 the program has errors, 2 usage or I/O error.

#include <CLI/CLI.hpp>
#include <functional>

namespace canopy::cli {

using Command = std::function<int()>;

/// Options every compiling subcommand shares.
struct FrontEndOptions {
  std::string diagnostics = "text";  ///< text | json
  std::string color = "auto";        ///< auto | always | never
  std::vector<std::string> node_manifests;
};
void addFrontEndOptions(CLI::App& app, FrontEndOptions& options);

Command addCheck(CLI::App& app);
Command addCompile(CLI::App& app);
Command addGraph(CLI::App& app);
Command addFmt(CLI::App& app);
Command addTrace(CLI::App& app);
Command addNodes(CLI::App& app);
Command addAgent(CLI::App& app);
Command addSim(CLI::App& app);
Command addTest(CLI::App& app);
Command addKeys(CLI::App& app);
Command addMonitor(CLI::App& app);
/// `canopy sim --monitor [ADDR:]PORT`: the `canopy monitor` command line for the run's bundle
/// and world (the launcher adds the domain), with `secure` the keys directory of a secured run;
/// empty, with the reason printed, for a bad address.
std::vector<std::string> monitorCommand(const std::string& canopy, const std::string& address,
                                        const std::string& bundle, const std::string& world,
                                        const std::string& secure);

}  // namespace canopy::cli

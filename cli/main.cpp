// canopy: one program in, one behavior tree per robot out.

#include <pthread.h>

#include <iostream>
#include <map>

#include "canopy/format/version.h"
#include "commands.h"

namespace {

constexpr const char* kOverview =
    R"(canopy compiles one .task program — a planner, its robots and the behavior
trees they run — into one executable tree per host, split at every place
where a subtree runs on another host, and runs them over DDS.

Start here:
  canopy check examples/patrol/patrol.task                 report every error
  canopy compile --emit=split examples/patrol/patrol.task  one tree per host
  canopy graph examples/patrol/patrol.task -o patrol.svg   the same as a picture
  canopy compile examples/patrol/patrol.task -o patrol/    the bundle agents run
  canopy help SUBCOMMAND                                   what a subcommand does)";

struct Args {
  int argc;
  char** argv;
  int status;
};

int run(int argc, char** argv) {
  CLI::App app(kOverview, "canopy");
  app.require_subcommand(0, 1);
  app.set_version_flag("--version", "canopy " CANOPY_VERSION);
  std::map<std::string, canopy::cli::Command> commands;
  commands["check"] = canopy::cli::addCheck(app);
  commands["compile"] = canopy::cli::addCompile(app);
  commands["graph"] = canopy::cli::addGraph(app);
  commands["fmt"] = canopy::cli::addFmt(app);
  commands["trace"] = canopy::cli::addTrace(app);
  commands["nodes"] = canopy::cli::addNodes(app);
  commands["agent"] = canopy::cli::addAgent(app);
  commands["sim"] = canopy::cli::addSim(app);
  commands["test"] = canopy::cli::addTest(app);
  commands["keys"] = canopy::cli::addKeys(app);
  commands["monitor"] = canopy::cli::addMonitor(app);

  auto* help = app.add_subcommand("help", "Explain a subcommand: canopy help compile");
  std::string topic;
  help->add_option("subcommand", topic, "The subcommand to explain");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (help->parsed()) {
    if (topic.empty()) {
      std::cout << app.help();
      return 0;
    }
    try {
      std::cout << app.get_subcommand(topic)->help();
      return 0;
    } catch (const CLI::OptionNotFound&) {
      std::cerr << "canopy: error: there is no subcommand `" << topic << "`\n" << app.help();
      return 2;
    }
  }
  for (auto& [name, command] : commands) {
    if (app.got_subcommand(name)) return command();
  }
  std::cout << app.help();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // The front end recurses over the program's nesting, which the parser
  // bounds; a large stack keeps that bound far from the system's limit.
  Args args{argc, argv, 2};
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  pthread_attr_setstacksize(&attr, std::size_t{256} << 20);
  pthread_t thread;
  auto body = [](void* p) -> void* {
    auto* a = static_cast<Args*>(p);
    a->status = run(a->argc, a->argv);
    return nullptr;
  };
  if (pthread_create(&thread, &attr, body, &args) != 0) return run(argc, argv);
  pthread_join(thread, nullptr);
  return args.status;
}

// `canopy trace` and `canopy nodes`: thin layers over the runtime library's
// transition-log reader and node registry.

#include <iostream>

#include "canopy/engine/registry.h"
#include "canopy/engine/transition_log.h"
#include "canopy/format/duration.h"
#include "commands.h"

namespace canopy::cli {
namespace {

/// An option's time (format/duration.h): "1.5" (seconds), "250ms", "2min". Prints why not.
bool parseTime(const char* option, const std::string& text, format::Duration& out) {
  const format::DurationParse parsed = format::parseDuration(text, format::DurationSyntax::Option);
  if (!parsed) {
    std::cerr << "canopy: error: " << option << ": " << parsed.error << '\n';
    return false;
  }
  out = *parsed.value;
  return true;
}

}  // namespace

Command addTrace(CLI::App& app) {
  auto* cmd = app.add_subcommand("trace", "Print transition logs: what every node did, and when");
  cmd->footer(
      "A transition log has one record per status change of a host's tree (see\n"
      "engine/include/canopy/engine/transition_log.h, docs/traces.md). Several logs\n"
      "(one per host) are merged in causal order: a host's records that follow a goal\n"
      "or reply it took in come after the other host's records that sent it, whatever\n"
      "the clocks say; otherwise by time, so the time column of different hosts may go\n"
      "back. Times are seconds, or take a unit: 1.5s, 250ms, 20us, 2min.\n"
      "The log of an agent that was killed reads up to its last record; a record cut\n"
      "off while being written is reported (a warning naming its byte), not an error.\n"
      "A `for each` runs one instance of its body per robot: their records show the\n"
      "robot in the path, `main/ForEach[t1]/Shuttle#1/go_to`, and --robot keeps one.\n"
      "Examples:\n"
      "  canopy trace run/tpu.trace run/r1.trace --node root/patrol\n"
      "  canopy trace run/tpu.trace --robot t1       what the planner did for robot t1\n"
      "  canopy trace run/r1.trace --at 12.5        the tree's state at 12.5 s");
  struct Options {
    std::vector<std::string> files;
    std::string host, node, robot, from, to, at;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("logs", o->files, "Transition log files")->required()->check(CLI::ExistingFile);
  cmd->add_option("--host", o->host, "Only this host");
  cmd->add_option("--node", o->node,
                  "Only this node path and the nodes below it (main/ForEach[t1]: one robot's "
                  "instance)");
  cmd->add_option("--robot", o->robot, "Only the records of this robot's `for each` instances");
  cmd->add_option("--from", o->from, "Only records at or after this time");
  cmd->add_option("--to", o->to, "Only records at or before this time");
  cmd->add_option("--at", o->at, "Instead of records, print each node's status at this time");
  return [o] {
    engine::TraceSet traces;
    try {
      traces = engine::TraceSet::load(o->files);
    } catch (const std::exception& e) {
      std::cerr << "canopy: error: " << e.what() << '\n';
      return 2;
    }
    // A log whose writer was killed may end in a torn record: what comes before it is whole.
    for (const std::string& w : traces.warnings()) std::cerr << "canopy: warning: " << w << '\n';
    engine::TraceFilter filter;
    filter.host = o->host;
    filter.node = o->node;
    filter.robot = o->robot;
    if (!o->from.empty() && !parseTime("--from", o->from, filter.from)) return 2;
    if (!o->to.empty() && !parseTime("--to", o->to, filter.to)) return 2;
    if (!o->host.empty() && traces.findHost(o->host) < 0) {
      std::cerr << "canopy: error: no log for host `" << o->host << "`\n";
      return 2;
    }
    if (!o->at.empty()) {
      format::Duration at;
      if (!parseTime("--at", o->at, at)) return 2;
      for (std::size_t h = 0; h < traces.hosts().size(); ++h) {
        if (!o->host.empty() && traces.hosts()[h].name != o->host) continue;
        std::cout << traces.hosts()[h].name << ":\n" << traces.formatState(static_cast<int>(h), at);
      }
      return 0;
    }
    for (const engine::TraceRecord& r : traces.select(filter)) {
      std::cout << traces.format(r) << '\n';
    }
    return 0;
  };
}

Command addNodes(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "nodes", "Write the node manifest of user C++ nodes, for `canopy check --nodes`");
  cmd->footer(
      "Loads each plugin (a shared library that registers nodes with CANOPY_REGISTER_NODE)\n"
      "and writes the JSON manifest of their names, ports and placement. The compiler\n"
      "checks calls of these nodes against it like the standard library's.\n"
      "Example:\n"
      "  canopy nodes build/examples/user-nodes/libwarehouse_nodes.so -o nodes.json\n"
      "  canopy check --nodes nodes.json examples/user-nodes/programs/warehouse.task");
  auto plugins = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>();
  cmd->add_option("plugins", *plugins, "Plugin shared libraries")->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", *out, "Write the manifest here instead of standard output");
  return [plugins, out] {
    engine::NodeRegistry registry;
    try {
      for (const std::string& p : *plugins) registry.loadPlugin(p);
      if (out->empty()) {
        std::cout << registry.manifestJson();
      } else {
        registry.writeManifest(*out);
      }
    } catch (const std::exception& e) {
      std::cerr << "canopy: error: " << e.what() << '\n';
      return 2;
    }
    return 0;
  };
}

}  // namespace canopy::cli

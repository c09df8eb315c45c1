// `canopy monitor`: the web page of a finished run's report folder, or of a running fleet
// (canopy::monitor, docs/monitor.md).

#include <chrono>
#include <csignal>
#include <iostream>
#include <memory>
#include <string>
#include <thread>

#include "canopy/dds/fleet_security.h"
#include "canopy/format/duration.h"
#include "canopy/monitor/live_monitor.h"
#include "canopy/monitor/page_files.h"
#include "canopy/monitor/report_view.h"
#include "canopy/monitor/web_server.h"
#include "canopy/sim_launcher/simulation.h"
#include "commands.h"

namespace canopy::cli {
namespace {

volatile std::sig_atomic_t stop_requested = 0;
void requestStop(int) {
  stop_requested = 1;
}

struct MonitorOptions {
  std::string report;
  std::string bundle;
  std::string world;
  std::uint32_t domain = 0;
  std::string partition;
  std::string discovery_server;
  std::string secure;
  std::string observer = sim_launcher::kSimObserver;
  std::string bind = "127.0.0.1";
  std::uint16_t port = 8080;
  std::string at;
};

/// "t=12.5" out of a query string; 0 without one.
format::Duration queryTime(std::string_view query) {
  for (std::size_t start = 0; start <= query.size();) {
    std::size_t end = query.find('&', start);
    if (end == std::string_view::npos) end = query.size();
    const std::string_view pair = query.substr(start, end - start);
    if (pair.starts_with("t=")) {
      const format::DurationParse parsed =
          format::parseDuration(pair.substr(2), format::DurationSyntax::Option);
      if (parsed) return *parsed.value;
    }
    start = end + 1;
  }
  return format::Duration(0);
}

/// Until SIGINT or SIGTERM. Polls: the signal may be delivered to any of the process's
/// threads (DDS's, the server's), so pause() on this one might never return.
int waitForSignal() {
  std::signal(SIGINT, requestStop);
  std::signal(SIGTERM, requestStop);
  while (!stop_requested) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  return 0;
}

monitor::WebServerOptions serverOptions(const MonitorOptions& o) {
  monitor::WebServerOptions options;
  options.bind = o.bind;
  options.port = o.port;
  options.log = [](const std::string& line) { std::cerr << "canopy monitor: " << line << '\n'; };
  return options;
}

std::string url(const MonitorOptions& o, std::uint16_t port) {
  return "http://" + o.bind + ":" + std::to_string(port) + "/";
}

int runReport(const MonitorOptions& o) {
  std::unique_ptr<monitor::ReportView> view;
  try {
    view = std::make_unique<monitor::ReportView>(o.report);
  } catch (const std::exception& e) {
    std::cerr << "canopy: error: " << e.what() << '\n';
    return 2;
  }
  for (const std::string& w : view->warnings()) std::cerr << "canopy: warning: " << w << '\n';
  const std::string fleet = view->fleet().dump();
  auto api = [&](std::string_view path,
                 std::string_view query) -> std::optional<monitor::HttpReply> {
    if (path == "/api/mode")
      return monitor::HttpReply{200, "application/json", R"({"mode":"report"})"};
    if (path == "/api/fleet") return monitor::HttpReply{200, "application/json", fleet};
    if (path == "/api/state") {
      return monitor::HttpReply{200, "application/json", view->stateAt(queryTime(query)).dump()};
    }
    return std::nullopt;
  };
  try {
    monitor::WebServer server(serverOptions(o), monitor::pageFiles(), api, {});
    std::string page = url(o, server.port());
    if (!o.at.empty()) page += "?at=" + o.at;
    std::cout << "canopy monitor: serving " << o.report << " on " << page << " (Ctrl-C stops)"
              << std::endl;
    return waitForSignal();
  } catch (const std::exception& e) {
    std::cerr << "canopy: error: " << e.what() << '\n';
    return 2;
  }
}

int runLive(const MonitorOptions& o) {
  std::vector<std::string> warnings;
  monitor::FleetDescription fleet;
  try {
    fleet = monitor::loadFleetDescription(o.bundle, o.world, warnings);
  } catch (const std::exception& e) {
    std::cerr << "canopy: error: " << e.what() << '\n';
    return 2;
  }
  for (const std::string& w : warnings) std::cerr << "canopy: warning: " << w << '\n';
  monitor::LiveOptions options;
  options.domain_id = o.domain;
  options.partition = o.partition;
  options.discovery_server = o.discovery_server;
  options.server = serverOptions(o);
  try {
    if (!o.secure.empty()) {
      // An observer's certificate: its permissions let it read /sim_state only.
      options.security = dds::observerSecurity(o.secure, o.bundle, o.observer);
    }
    monitor::LiveMonitor live(std::move(fleet), options);
    std::cout << "canopy monitor: serving domain " << o.domain << " on " << url(o, live.port())
              << " (Ctrl-C stops)" << std::endl;
    return waitForSignal();
  } catch (const std::exception& e) {
    std::cerr << "canopy: error: " << e.what() << '\n';
    return 2;
  }
}

}  // namespace

Command addMonitor(CLI::App& app) {
  auto* cmd = app.add_subcommand("monitor", "Watch a fleet's trees, map and channels in a browser");
  cmd->footer(
      "canopy monitor BUNDLE watches a running fleet: it joins the domain and partition as\n"
      "an observer that only reads (the agents' tree telemetry, `canopy agent --publish-tree`,\n"
      "the simulator's telemetry and every channel's command, state and status) and serves a\n"
      "page with the map, every host's tree coloured by status, the channels and the event\n"
      "log. `canopy sim --monitor [ADDR:]PORT` starts it with a run.\n"
      "\n"
      "With --report DIR, serves the page of a finished run (the folder `canopy sim` or\n"
      "`canopy test` writes): a timeline slider, every host's tree coloured by each node's\n"
      "status at that moment (the states `canopy trace --at` prints) and the robots on the\n"
      "map. The page is served on 127.0.0.1 unless --bind says otherwise; it is read-only.\n"
      "\n"
      "Examples:\n"
      "  canopy monitor patrol/ --world examples/maps/lab.world.yaml --domain 7\n"
      "  canopy monitor --report /tmp/canopy-sim-run-X --port 8080\n"
      "  canopy monitor --report DIR --at 41.5        open the page at 41.5 s");
  auto o = std::make_shared<MonitorOptions>();
  cmd->add_option("bundle", o->bundle, "The running fleet's bundle (canopy compile -o DIR)")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--world", o->world, "The world file, for the map");
  cmd->add_option("--domain", o->domain, "The fleet's DDS domain (default 0)");
  cmd->add_option("--partition", o->partition, "The fleet's DDS partition");
  cmd->add_option("--discovery-server", o->discovery_server,
                  "IP:PORT of the fleet's Fast DDS discovery server");
  cmd->add_option("--secure", o->secure,
                  "A secured fleet's keys directory: join it with an observer's certificate");
  cmd->add_option("--observer", o->observer,
                  "The observer certificate's name (default sim_monitor)");
  cmd->add_option("--report", o->report, "A run report folder")->check(CLI::ExistingDirectory);
  cmd->add_option("--bind", o->bind, "The address to serve on (default 127.0.0.1)");
  cmd->add_option("--port", o->port, "The port to serve on (default 8080; 0: any free one)");
  cmd->add_option("--at", o->at, "Report mode: the time the page opens at (seconds)");
  return [o] {
    if (o->report.empty() == o->bundle.empty()) {
      std::cerr << "canopy: error: monitor: give a running fleet's BUNDLE or --report DIR\n";
      return 2;
    }
    return o->report.empty() ? runLive(*o) : runReport(*o);
  };
}

std::vector<std::string> monitorCommand(const std::string& canopy, const std::string& address,
                                        const std::string& bundle, const std::string& world,
                                        const std::string& secure) {
  const std::size_t colon = address.rfind(':');
  const std::string bind = colon == std::string::npos ? "127.0.0.1" : address.substr(0, colon);
  const std::string port = colon == std::string::npos ? address : address.substr(colon + 1);
  const bool digits = !port.empty() && port.size() <= 5 &&
                      port.find_first_not_of("0123456789") == std::string::npos;
  if (!digits || std::stoul(port) > 65535 || bind.empty()) {
    std::cerr << "canopy: error: --monitor: `" << address << "` is not [ADDR:]PORT\n";
    return {};
  }
  std::cout << "canopy sim: monitor on http://" << bind << ":" << port << "/" << std::endl;
  std::vector<std::string> command = {canopy,   "monitor", bundle,   "--world", world,
                                      "--bind", bind,      "--port", port};
  if (!secure.empty()) command.insert(command.end(), {"--secure", secure});
  return command;
}

}  // namespace canopy::cli

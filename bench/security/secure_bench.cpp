// canopy_secure_bench: what DDS Security costs canopy's action protocol. For each governance
// (none; canopy's own, all ENCRYPT; RTPS messages only signed; SIGN only) a server process and a
// client process meet on loopback: the time from creating the client's participant to a matched
// server (discovery plus, when secured, the PKI-DH handshake), then N action round trips from
// send() to the SUCCEEDED reply. Keys and permissions are made in a scratch directory with
// canopy::security, as `canopy keys` and `canopy compile --secure` make them.
//
//   canopy_secure_bench [--domain D] [--n N] [--warmup W] [--only K]
//
// --only K runs the K-th governance alone (0-3): one after another in one process, a mode's
// discovery can be slowed by the one before it.

#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "canopy/dds/participant.h"
#include "canopy/engine/clock.h"
#include "canopy/security/keys.h"
#include "canopy/security/policy.h"
#include "canopy/security/smime.h"

namespace {

namespace fs = std::filesystem;
namespace cdds = canopy::dds;
namespace engine = canopy::engine;
namespace security = canopy::security;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

constexpr const char* kChannel = "/bench/act";

struct Mode {
  std::string name;
  /// Replacements applied to canopy's governance; `secure` false: no security at all.
  bool secure = true;
  std::vector<std::pair<std::string, std::string>> edits;
};

std::string edited(std::string text, const Mode& mode) {
  for (const auto& [from, to] : mode.edits) {
    for (auto at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) {
      text.replace(at, from.size(), to);
    }
  }
  return text;
}

/// Everything allowed for `host`: the bench measures protection, not the rules.
std::string allowAll(const security::Identity& id) {
  return fmt::format(
      "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<dds><permissions><grant name=\"{}\">"
      "<subject_name>{}</subject_name><validity><not_before>{}</not_before><not_after>{}"
      "</not_after></validity><allow_rule><domains><id_range><min>0</min><max>232</max>"
      "</id_range></domains><publish><topics><topic>*</topic></topics><partitions><partition>*"
      "</partition></partitions></publish><subscribe><topics><topic>*</topic></topics>"
      "<partitions><partition>*</partition></partitions></subscribe></allow_rule>"
      "<default>DENY</default></grant></permissions></dds>\n",
      id.name, id.subject, id.not_before, id.not_after);
}

cdds::ParticipantSecurity credentials(const fs::path& keys, const fs::path& docs,
                                      const std::string& host) {
  cdds::ParticipantSecurity s;
  s.identity_ca = (keys / security::kCaCertFile).string();
  s.identity_certificate = security::hostCertificatePath(keys, host).string();
  s.private_key = security::hostKeyPath(keys, host).string();
  s.governance = (docs / "governance.p7s").string();
  s.permissions = (docs / (host + ".p7s")).string();
  return s;
}

cdds::ParticipantOptions options(std::uint32_t domain, const std::string& name,
                                 cdds::ParticipantSecurity s) {
  cdds::ParticipantOptions o;
  o.domain_id = domain;
  o.name = name;
  o.security = std::move(s);
  return o;
}

[[noreturn]] void serve(std::uint32_t domain, cdds::ParticipantSecurity s) {
  cdds::DdsParticipant participant(options(domain, "bench-server", std::move(s)));
  auto server = participant.makeServer(kChannel);
  engine::WakeSignal wake;
  server->setWakeCallback([&] { wake.notify(); });
  for (;;) {
    engine::GoalMessage goal;
    while (server->poll(goal)) {
      if (goal.kind != engine::GoalMessageKind::Goal) continue;
      server->send({goal.goal_id, engine::ReplyKind::Accepted, {}});
      server->send({goal.goal_id, engine::ReplyKind::Succeeded, {}});
    }
    wake.waitUntil(Clock::now() + 100ms);
  }
}

struct Result {
  double discovery_ms = 0;
  std::vector<double> round_trips_us;
};

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

Result measure(std::uint32_t domain, const cdds::ParticipantSecurity& client_security, int warmup,
               int n) {
  Result r;
  const auto start = Clock::now();
  cdds::DdsParticipant participant(options(domain, "bench-client", client_security));
  auto client = participant.makeClient(kChannel);
  if (!client->waitForServer(60s)) throw std::runtime_error("no server within 60 s");
  r.discovery_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  engine::WakeSignal wake;
  client->setWakeCallback([&] { wake.notify(); });
  for (int i = 0; i < warmup + n; ++i) {
    const std::uint64_t id = static_cast<std::uint64_t>(i) + 1;
    const auto sent = Clock::now();
    client->send({id, engine::GoalMessageKind::Goal, {}});
    bool done = false;
    while (!done) {
      engine::ReplyMessage reply;
      while (client->poll(reply)) {
        done = done || (reply.goal_id == id && reply.kind == engine::ReplyKind::Succeeded);
      }
      if (!done && !wake.waitUntil(sent + 10s) && Clock::now() > sent + 10s) {
        throw std::runtime_error("a round trip took over 10 s");
      }
    }
    if (i >= warmup) {
      r.round_trips_us.push_back(
          std::chrono::duration<double, std::micro>(Clock::now() - sent).count());
    }
  }
  return r;
}

double loadAverage() {
  std::ifstream in("/proc/loadavg");
  double one = 0;
  in >> one;
  return one;
}

}  // namespace

int main(int argc, char** argv) {
  std::uint32_t domain = 220;
  int n = 1000;
  int warmup = 100;
  int only = -1;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--domain") domain = static_cast<std::uint32_t>(std::stoul(argv[i + 1]));
    if (flag == "--n") n = std::stoi(argv[i + 1]);
    if (flag == "--warmup") warmup = std::stoi(argv[i + 1]);
    if (flag == "--only") only = std::stoi(argv[i + 1]);
  }
  const fs::path scratch =
      fs::temp_directory_path() / fmt::format("canopy-secure-bench-{}", getpid());
  fs::remove_all(scratch);
  const fs::path keys = scratch / "keys";
  security::initFleet(keys);
  security::IssueOptions issue;
  issue.name = "client";
  const security::Identity client_id = security::issueHost(keys, issue);
  issue.name = "server";
  const security::Identity server_id = security::issueHost(keys, issue);

  const std::vector<Mode> modes = {
      {"none (no DDS Security)", false, {}},
      {"canopy's governance (all ENCRYPT)", true, {}},
      {"RTPS messages SIGN, the rest ENCRYPT",
       true,
       {{"<rtps_protection_kind>ENCRYPT", "<rtps_protection_kind>SIGN"}}},
      {"SIGN only (no confidentiality)",
       true,
       {{"protection_kind>ENCRYPT", "protection_kind>SIGN"}}},
  };
  fmt::print(
      "canopy_secure_bench: domain {}, UDPv4 loopback, {} round trips after {} warm-up, "
      "load average {:.2f} at start\n\n",
      domain, n, warmup, loadAverage());
  fmt::print("| governance | discovery + handshake (ms) | median (µs) | p90 (µs) | p99 (µs) |\n");
  fmt::print("|---|---|---|---|---|\n");
  int status = 0;
  for (std::size_t m = 0; m < modes.size(); ++m) {
    if (only >= 0 && m != static_cast<std::size_t>(only)) continue;
    const fs::path docs = scratch / fmt::format("mode{}", m);
    fs::create_directories(docs);
    cdds::ParticipantSecurity client, server;
    if (modes[m].secure) {
      std::ofstream(docs / "governance.p7s")
          << security::signDocument(keys, edited(security::governanceXml(), modes[m]));
      std::ofstream(docs / "client.p7s") << security::signDocument(keys, allowAll(client_id));
      std::ofstream(docs / "server.p7s") << security::signDocument(keys, allowAll(server_id));
      client = credentials(keys, docs, "client");
      server = credentials(keys, docs, "server");
    }
    const pid_t child = fork();
    if (child == 0) serve(domain, server);
    try {
      const Result r = measure(domain, client, warmup, n);
      fmt::print("| {} | {:.0f} | {:.0f} | {:.0f} | {:.0f} |\n", modes[m].name, r.discovery_ms,
                 percentile(r.round_trips_us, 0.5), percentile(r.round_trips_us, 0.9),
                 percentile(r.round_trips_us, 0.99));
    } catch (const std::exception& e) {
      fmt::print("| {} | failed: {} | | | |\n", modes[m].name, e.what());
      status = 1;
    }
    std::fflush(stdout);
    kill(child, SIGKILL);
    waitpid(child, nullptr, 0);
    // The next mode's participants must not meet this one's leftovers.
    std::this_thread::sleep_for(500ms);
  }
  fmt::print("\nload average {:.2f} at the end\n", loadAverage());
  fs::remove_all(scratch);
  return status;
}

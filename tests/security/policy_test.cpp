// The governance and permissions derived from a manifest, pinned by golden files
// (CANOPY_UPDATE_GOLDEN=1 rewrites them), and the problems the rules find.

#include "canopy/security/policy.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "canopy/format/channel_names.h"

namespace {

namespace fs = std::filesystem;
using namespace canopy;
using namespace canopy::security;

const fs::path kGolden = CANOPY_SECURITY_GOLDEN;
const std::string kDigest = "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef";

format::BundleChannel channel(std::uint32_t index, const std::string& name,
                              const std::string& client, const std::string& server) {
  format::BundleChannel c;
  c.index = index;
  c.name = name;
  c.client = client;
  c.server = server;
  const format::ChannelTopics t = format::channelTopics(name);
  c.command_topic = t.command;
  c.state_topic = t.state;
  c.status_topic = t.status;
  return c;
}

/// A planner, two named robots and an open type, as a compiled `robot *: Worker` fleet has.
format::BundleManifest fleet() {
  format::BundleManifest m;
  auto host = [](std::string name, std::string kind, std::string type) {
    format::BundleHost h;
    h.name = std::move(name);
    h.kind = std::move(kind);
    h.robot_type = std::move(type);
    return h;
  };
  m.hosts = {host("tpu", "planner", ""), host("r1", "robot", "Worker"),
             host("r2", "robot", "Worker")};
  format::BundleRobotType worker;
  worker.name = "Worker";
  worker.open = true;
  m.robot_types = {worker};
  m.channels = {channel(1, "/r1/work", "tpu", "r1"), channel(2, "/r1/dock", "tpu", "r1"),
                channel(3, "/r2/work", "tpu", "r2"), channel(4, "~/work", "tpu", "each_Worker")};
  return m;
}

Identity identity(const std::string& name, const std::string& type = {}) {
  Identity id;
  id.name = name;
  id.robot_type = type;
  id.subject = "CN=" + name + (type.empty() ? "" : ",OU=" + type) + ",O=canopy fleet";
  id.not_before = "2026-01-01T00:00:00";
  id.not_after = "2027-01-01T00:00:00";
  id.serial = "01";
  return id;
}

Identity observer(const std::string& name) {
  Identity id = identity(name);
  id.observer = true;
  id.subject = "CN=" + name + ",OU=canopy observer,O=canopy fleet";
  return id;
}

std::vector<Identity> fleetIdentities() {
  return {identity("r1"),  identity("r2"),          identity("t7", "Worker"),
          identity("tpu"), identity("x1", "Other"), observer("monitor")};
}

void expectGolden(const std::string& file, const std::string& actual) {
  const fs::path path = kGolden / file;
  if (std::getenv("CANOPY_UPDATE_GOLDEN")) {
    std::ofstream(path, std::ios::binary) << actual;
    return;
  }
  std::ifstream in(path, std::ios::binary);
  ASSERT_TRUE(in) << path << " is missing: run with CANOPY_UPDATE_GOLDEN=1 to write it";
  std::stringstream expected;
  expected << in.rdbuf();
  EXPECT_EQ(actual, expected.str())
      << "differs from " << path << " (CANOPY_UPDATE_GOLDEN=1 rewrites it)";
}

TEST(Policy, GovernanceRefusesTheUnauthenticatedAndEncrypts) {
  expectGolden("governance.xml", governanceXml());
}

TEST(Policy, EachHostGetsItsOwnTopicsInTheBundlesPartition) {
  const SecurityPolicy p = derivePolicy(fleet(), kDigest, fleetIdentities());
  EXPECT_TRUE(p.problems.empty());
  ASSERT_EQ(p.permissions.size(), 5u);
  // Manifest order, observers, then the open type's robots; x1 is of no type of the program.
  EXPECT_EQ(p.permissions[0].host, "tpu");
  EXPECT_EQ(p.permissions[1].host, "r1");
  EXPECT_EQ(p.permissions[2].host, "r2");
  EXPECT_EQ(p.permissions[3].host, "monitor");
  EXPECT_EQ(p.permissions[4].host, "t7");
  for (const auto& d : p.permissions) expectGolden(d.host + ".permissions.xml", d.xml);
  EXPECT_EQ(p.governance, governanceXml());
}

TEST(Policy, ARobotThatCallsAnotherRobotIsAProblem) {
  format::BundleManifest m = fleet();
  m.channels.push_back(channel(5, "/r2/scan", "r1", "r2"));
  const SecurityPolicy p = derivePolicy(m, kDigest, fleetIdentities());
  ASSERT_EQ(p.problems.size(), 1u);
  EXPECT_EQ(p.problems[0].host, "r1");
  EXPECT_EQ(p.problems[0].message,
            "`r1` is the client of channel /r2/scan, but only the planner may publish a command "
            "topic (/r2/scan/command)");
}

TEST(Policy, AChannelServedOutsideItsRobotsNamespaceIsAProblem) {
  format::BundleManifest m = fleet();
  m.channels.push_back(channel(5, "/r1/take", "tpu", "r2"));
  const SecurityPolicy p = derivePolicy(m, kDigest, fleetIdentities());
  ASSERT_EQ(p.problems.size(), 1u);
  EXPECT_EQ(p.problems[0].host, "r2");
}

TEST(Policy, AHostWithoutACertificateOrWithAJoinersIsAProblem) {
  std::vector<Identity> ids = {identity("tpu"), identity("r2", "Worker")};
  const SecurityPolicy p = derivePolicy(fleet(), kDigest, ids);
  ASSERT_EQ(p.problems.size(), 2u);
  EXPECT_EQ(p.problems[0].message,
            "no certificate was issued for host `r1` (canopy keys issue KEYS --host r1)");
  EXPECT_NE(p.problems[1].message.find("the certificate of `r2` is a joining robot's"),
            std::string::npos);
  ASSERT_EQ(p.permissions.size(), 1u);
  EXPECT_EQ(p.permissions[0].host, "tpu");
}

TEST(Policy, PresenceTopicsAreTheTransports) {
  EXPECT_EQ(presenceTopics(true, "tpu"),
            (std::vector<std::string>{"canopy/presence/planners", "canopy/presence/robots",
                                      "canopy/presence/host/tpu"}));
  EXPECT_EQ(presenceTopics(false, "r1"),
            (std::vector<std::string>{"canopy/presence/robots", "canopy/presence/planners",
                                      "canopy/presence/host/r1"}));
}

}  // namespace

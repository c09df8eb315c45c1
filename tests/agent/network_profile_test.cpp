// `canopy-agent --network-profile`: the spec and file forms, and a clear error for every bad
// item (agent_options.h).

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "canopy/agent/agent_options.h"

namespace canopy::agent {
namespace {

std::string errorOf(const std::string& spec) {
  try {
    loadNetworkProfile("--network-profile", spec);
  } catch (const OptionError& e) {
    return e.what();
  }
  return "no error";
}

TEST(NetworkProfile, ASpecSetsThePercentagesItNames) {
  const dds::NetworkProfile p = loadNetworkProfile("--network-profile", "loss=10%, heartbeat=5");
  EXPECT_EQ(p.loss, 10);
  EXPECT_EQ(p.heartbeat, 5);
  EXPECT_EQ(p.data, 0);
  EXPECT_TRUE(p.lossy());
  EXPECT_FALSE(loadNetworkProfile("--network-profile", "loss=0%").lossy());
}

TEST(NetworkProfile, AFileHoldsOneItemPerLineWithComments) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("canopy-wifi-" + std::to_string(::getpid()) + ".profile");
  std::ofstream(path) << "# a bad Wi-Fi\nloss=30%\nacknack=20%  # on top\n\ngap=1\n";
  const dds::NetworkProfile p = loadNetworkProfile("--network-profile", path.string());
  EXPECT_EQ(p.loss, 30);
  EXPECT_EQ(p.acknack, 20);
  EXPECT_EQ(p.gap, 1);
  std::ofstream(path) << "loss=lots\n";
  try {
    loadNetworkProfile("--network-profile", path.string());
    ADD_FAILURE() << "no error";
  } catch (const OptionError& e) {
    EXPECT_EQ(std::string(e.what()), "--network-profile " + path.string() +
                                         ": loss: `lots` is not a whole percent from 0 to 100");
  }
  std::filesystem::remove(path);
}

TEST(NetworkProfile, EveryBadItemIsAClearError) {
  EXPECT_EQ(errorOf("loss"), "--network-profile: `loss` is not KEY=N%");
  EXPECT_EQ(errorOf("los=10%"),
            "--network-profile: unknown key `los` (loss, data, data_frag, "
            "heartbeat, acknack, gap)");
  EXPECT_EQ(errorOf("loss=101%"),
            "--network-profile: loss: `101` is not a whole percent from 0 to 100");
  EXPECT_EQ(errorOf("loss=2.5%"),
            "--network-profile: loss: `2.5` is not a whole percent from 0 to 100");
  EXPECT_EQ(errorOf("loss=%"), "--network-profile: loss: `` is not a whole percent from 0 to 100");
}

TEST(NetworkProfile, NeedsTheUdpTransport) {
  AgentOptions o;
  o.bundle_dir = "b";
  o.hosts = {"r1"};
  o.transport = "shm";
  o.network.loss = 10;
  EXPECT_THROW(validate(o), OptionError);
  o.transport = "udp";
  EXPECT_NO_THROW(validate(o));
}

}  // namespace
}  // namespace canopy::agent

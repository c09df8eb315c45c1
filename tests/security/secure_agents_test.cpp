// Secured `canopy agent` processes (--secure) over loopback DDS against attacking participants
// made here with the transport's own client and server endpoints, so that what they send is a
// well-formed goal a robot would run if it reached it. Each attack has a control that shows the
// same attack succeeding where it is allowed. Domain ids 210-219.

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "agent_process.h"
#include "canopy/dds/participant.h"
#include "canopy/format/bundle.h"
#include "canopy/security/keys.h"
#include "canopy/security/policy.h"
#include "canopy/security/secure_bundle.h"
#include "canopy/security/smime.h"
#include "issue_options.h"

namespace {

using canopy::agent::testing::ChildProcess;
using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace dds = canopy::dds;
namespace format = canopy::format;
namespace security = canopy::security;

const std::string kCanopy = CANOPY_BIN;
const std::string kPlugin = CANOPY_WORK_NODES;
const fs::path kPrograms = CANOPY_SECURITY_PROGRAMS;
constexpr auto kStart = 30s;
/// How long an attack is given to work; the control attacks work in well under this.
constexpr auto kAttack = 8s;

std::string readFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// What an attacker needs to speak a bundle's channel: its partition and contract.
struct ChannelTarget {
  std::string channel;
  std::string partition;
  dds::ChannelContract contract;
  std::vector<format::BundleField> command;
};

ChannelTarget target(const fs::path& bundle, const std::string& server) {
  const std::string text = readFile(bundle / "manifest.json");
  const format::BundleManifest m = format::readManifest(text);
  const std::string digest = format::sha256Hex(text);
  for (const auto& c : m.channels) {
    if (c.server != server) continue;
    ChannelTarget t{c.name, "canopy.bundle-" + digest.substr(0, 16), {}, c.command};
    t.contract.bundle_digest = std::stoull(digest.substr(0, 16), nullptr, 16);
    for (const auto& f : c.command) t.contract.command.push_back(f.type);
    for (const auto& f : c.state) t.contract.state.push_back(f.type);
    return t;
  }
  ADD_FAILURE() << "no channel served by " << server;
  return {};
}

/// A goal for a Work channel: label and duration.
canopy::engine::GoalMessage goal(const ChannelTarget& t, const std::string& label) {
  canopy::engine::GoalMessage g;
  g.goal_id = 1;
  for (const auto& f : t.command) {
    if (f.type.base == format::BaseType::String) {
      g.command.emplace_back(label);
    } else {
      g.command.push_back(format::Value::zero(f.type));
    }
  }
  return g;
}

class SecureAgents : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch = fs::temp_directory_path() / ("canopy-secure-agents-" + std::to_string(getpid()));
    fs::remove_all(scratch);
    fs::create_directories(scratch);
    keys = scratch / "keys";
    run({"nodes", kPlugin, "-o", (scratch / "nodes.json").string()});
    run({"keys", "init", keys.string()});
    for (const char* host : {"tpu", "r1", "r2"}) {
      run({"keys", "issue", keys.string(), "--host", host});
    }
    run({"keys", "issue", keys.string(), "--robot-type", "Worker", "--name", "t7"});
    compile("idle_r1", true);
    compile("secret", true);
    compile("secret", false);
    compile("idle_r1", false);
    compile("join", true);
    // A rogue CA: what a robot's owner can sign with.
    rogue = scratch / "rogue";
    security::initFleet(rogue);
  }
  static void TearDownTestSuite() { fs::remove_all(scratch); }

  static void run(std::vector<std::string> args) {
    ChildProcess p(kCanopy, std::move(args));
    const int code = p.wait(60s);
    ASSERT_EQ(code, 0) << p.errText();
  }
  static void compile(const std::string& program, bool secure) {
    std::vector<std::string> args = {"compile", (kPrograms / (program + ".task")).string(), "-o",
                                     (scratch / (program + (secure ? "" : "-open"))).string()};
    if (secure) args.insert(args.end(), {"--secure", keys.string()});
    args.insert(args.end(), {"--nodes", (scratch / "nodes.json").string()});
    run(std::move(args));
  }

  static std::unique_ptr<ChildProcess> agent(const fs::path& bundle, const std::string& host,
                                             int domain, bool secure = true,
                                             const fs::path& secure_dir = {}) {
    std::vector<std::string> args = {
        "agent",    bundle.string(), "--host",  host, "--domain", std::to_string(domain),
        "--plugin", kPlugin,         "--lease", "1s"};
    if (secure)
      args.insert(args.end(), {"--secure", (secure_dir.empty() ? keys : secure_dir).string()});
    return std::make_unique<ChildProcess>(kCanopy, std::move(args));
  }
  static bool ready(ChildProcess& p, const std::string& host) {
    return p.waitForLine("canopy-agent: ready host=" + host, kStart);
  }

  /// `host`'s own files, as its agent uses them.
  static dds::ParticipantSecurity credentials(const fs::path& bundle, const std::string& host) {
    dds::ParticipantSecurity s;
    s.identity_ca = (keys / security::kCaCertFile).string();
    s.identity_certificate = security::hostCertificatePath(keys, host).string();
    s.private_key = security::hostKeyPath(keys, host).string();
    s.identity_crl = (keys / security::kCrlFile).string();
    s.governance = (bundle / security::kSecurityFolder / security::kGovernanceFile).string();
    s.permissions =
        (bundle / security::kSecurityFolder / security::kPermissionsFolder / (host + ".p7s"))
            .string();
    return s;
  }

  /// `host`'s certificate with governance and allow-everything permissions its owner signed with
  /// the rogue CA: what a compromised robot can make of its own files.
  static dds::ParticipantSecurity forged(const std::string& host) {
    dds::ParticipantSecurity s = credentials(scratch / "secret", host);
    const security::Identity id = security::readIdentity(s.identity_certificate);
    const std::string all =
        "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<dds><permissions><grant name=\"all\">"
        "<subject_name>" +
        id.subject + "</subject_name><validity><not_before>" + id.not_before +
        "</not_before><not_after>" + id.not_after +
        "</not_after></validity><allow_rule><domains><id_range><min>0</min><max>232</max>"
        "</id_range></domains><publish><topics><topic>*</topic></topics><partitions>"
        "<partition>*</partition></partitions></publish><subscribe><topics><topic>*</topic>"
        "</topics><partitions><partition>*</partition></partitions></subscribe></allow_rule>"
        "<default>ALLOW</default></grant></permissions></dds>\n";
    const fs::path dir = scratch / ("forged-" + host);
    fs::create_directories(dir);
    std::ofstream(dir / "governance.p7s")
        << security::signDocument(rogue, security::governanceXml());
    std::ofstream(dir / "permissions.p7s") << security::signDocument(rogue, all);
    s.permissions_ca = (rogue / security::kCaCertFile).string();
    s.governance = (dir / "governance.p7s").string();
    s.permissions = (dir / "permissions.p7s").string();
    return s;
  }

  static std::unique_ptr<dds::DdsParticipant> participant(int domain, const ChannelTarget& t,
                                                          dds::ParticipantSecurity s = {}) {
    dds::ParticipantOptions o;
    o.domain_id = static_cast<std::uint32_t>(domain);
    o.partition = t.partition;
    o.name = "attacker";
    o.security = std::move(s);
    return std::make_unique<dds::DdsParticipant>(o);
  }

  /// Sends `label` to r1's channel from `p`; true when r1 starts it within kAttack.
  static bool commandR1(dds::DdsParticipant& p, const ChannelTarget& t, ChildProcess& r1,
                        const std::string& label) {
    auto client = p.makeClient(t.channel, {}, t.contract);
    client->waitForServer(kAttack);
    client->send(goal(t, label));
    return r1.waitForLine("work start " + label, kAttack);
  }

  /// True when a server on r1's channel made by `p` receives a goal within kAttack.
  static bool readsR1Commands(dds::DdsParticipant& p, const ChannelTarget& t) {
    auto server = p.makeServer(t.channel, t.contract);
    const auto deadline = std::chrono::steady_clock::now() + kAttack;
    canopy::engine::GoalMessage g;
    while (std::chrono::steady_clock::now() < deadline) {
      if (server->poll(g)) return true;
      std::this_thread::sleep_for(50ms);
    }
    return false;
  }

  /// The planner and both robots of `bundle`, ready.
  struct Fleet {
    std::unique_ptr<ChildProcess> r1, r2, tpu;
  };
  static Fleet fleet(const fs::path& bundle, int domain, bool secure = true) {
    Fleet f{agent(bundle, "r1", domain, secure), agent(bundle, "r2", domain, secure),
            agent(bundle, "tpu", domain, secure)};
    EXPECT_TRUE(ready(*f.r1, "r1")) << f.r1->errText();
    EXPECT_TRUE(ready(*f.r2, "r2")) << f.r2->errText();
    EXPECT_TRUE(ready(*f.tpu, "tpu")) << f.tpu->errText();
    return f;
  }

  static inline fs::path scratch, keys, rogue;
};

TEST_F(SecureAgents, ThePlannersCertificateCommandsARobot) {
  const fs::path bundle = scratch / "idle_r1";
  Fleet f = fleet(bundle, 210);
  const ChannelTarget t = target(bundle, "r1");
  auto p = participant(210, t, credentials(bundle, "tpu"));
  EXPECT_TRUE(commandR1(*p, t, *f.r1, "control")) << f.r1->errText();
}

TEST_F(SecureAgents, AParticipantWithoutACertificateCannotCommandARobot) {
  const fs::path bundle = scratch / "idle_r1";
  Fleet f = fleet(bundle, 211);
  const ChannelTarget t = target(bundle, "r1");
  auto p = participant(211, t);
  EXPECT_FALSE(commandR1(*p, t, *f.r1, "rogue"));
}

TEST_F(SecureAgents, ARobotsCertificateCannotCommandAnotherRobot) {
  const fs::path bundle = scratch / "idle_r1";
  Fleet f = fleet(bundle, 212);
  const ChannelTarget t = target(bundle, "r1");
  // With its own permissions, r2's participant may not even make the endpoints.
  auto own = participant(212, t, credentials(bundle, "r2"));
  EXPECT_THROW(own->makeClient(t.channel, {}, t.contract), std::runtime_error);
  // With permissions it signed itself, r1 and the planner do not accept it.
  auto self_signed = participant(212, t, forged("r2"));
  EXPECT_FALSE(commandR1(*self_signed, t, *f.r1, "rogue"));
}

TEST_F(SecureAgents, ARobotsCertificateCannotActAsThePlanner) {
  const fs::path bundle = scratch / "idle_r1";
  Fleet f = fleet(bundle, 213);
  const ChannelTarget t = target(bundle, "r1");
  // r1's own participant may not write its own command topic: only the planner's may.
  auto own = participant(213, t, credentials(bundle, "r1"));
  EXPECT_THROW(own->makeClient(t.channel, {}, t.contract), std::runtime_error);
  // Nor may r2's certificate run as the planner's agent.
  const fs::path stolen = scratch / "stolen";
  fs::create_directories(stolen / security::kHostsFolder);
  fs::copy_file(keys / security::kCaCertFile, stolen / security::kCaCertFile,
                fs::copy_options::overwrite_existing);
  fs::copy_file(security::hostCertificatePath(keys, "r2"),
                security::hostCertificatePath(stolen, "tpu"), fs::copy_options::overwrite_existing);
  fs::copy_file(security::hostKeyPath(keys, "r2"), security::hostKeyPath(stolen, "tpu"),
                fs::copy_options::overwrite_existing);
  auto fake = agent(bundle, "tpu", 213, true, stolen);
  EXPECT_EQ(fake->wait(20s), 2);
  EXPECT_NE(
      fake->errText().find("refused: " + security::hostCertificatePath(stolen, "tpu").string() +
                           ": the certificate is `r2`'s (CN=r2,O=canopy fleet), not `tpu`'s"),
      std::string::npos)
      << fake->errText();
}

TEST_F(SecureAgents, ARobotsCertificateCannotReadAnotherRobotsCommands) {
  const fs::path bundle = scratch / "secret";
  const ChannelTarget t = target(bundle, "r1");
  auto own = participant(214, t, credentials(bundle, "r2"));
  EXPECT_THROW(own->makeServer(t.channel, t.contract), std::runtime_error);
  auto self_signed = participant(214, t, forged("r2"));
  auto server = self_signed->makeServer(t.channel, t.contract);
  Fleet f = fleet(bundle, 214);
  ASSERT_TRUE(f.r1->waitForLine("work start secret", kStart)) << f.r1->errText();
  canopy::engine::GoalMessage g;
  std::this_thread::sleep_for(2s);
  EXPECT_FALSE(server->poll(g));
}

TEST_F(SecureAgents, ControlWithoutSecurityAnyoneCommandsARobot) {
  const fs::path bundle = scratch / "idle_r1-open";
  Fleet f = fleet(bundle, 217, false);
  const ChannelTarget t = target(bundle, "r1");
  auto p = participant(217, t);
  EXPECT_TRUE(commandR1(*p, t, *f.r1, "rogue")) << f.r1->errText();
}

TEST_F(SecureAgents, CheckReportsAHostWithoutACertificate) {
  ChildProcess p(kCanopy, {"check", (kPrograms / "three.task").string(), "--secure", keys.string(),
                           "--nodes", (scratch / "nodes.json").string()});
  EXPECT_EQ(p.wait(60s), 1) << p.errText();
  EXPECT_NE(p.errText().find("three.task: error: security: no certificate was issued for host "
                             "`r3` (canopy keys issue KEYS --host r3)"),
            std::string::npos)
      << p.errText();
  ChildProcess ok(kCanopy, {"check", (kPrograms / "idle_r1.task").string(), "--secure",
                            keys.string(), "--nodes", (scratch / "nodes.json").string()});
  EXPECT_EQ(ok.wait(60s), 0) << ok.errText();
}

TEST_F(SecureAgents, ControlWithoutSecurityAnyoneReadsTheCommands) {
  const fs::path bundle = scratch / "secret-open";
  const ChannelTarget t = target(bundle, "r1");
  auto p = participant(215, t);
  auto server = p->makeServer(t.channel, t.contract);
  Fleet f = fleet(bundle, 215, false);
  ASSERT_TRUE(f.r1->waitForLine("work start secret", kStart)) << f.r1->errText();
  canopy::engine::GoalMessage g;
  const auto deadline = std::chrono::steady_clock::now() + kAttack;
  bool read = false;
  while (!read && std::chrono::steady_clock::now() < deadline) {
    read = server->poll(g);
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_TRUE(read);
  ASSERT_FALSE(g.command.empty());
}

TEST_F(SecureAgents, ARevokedPlannerCertificateCannotCommandARobotThatHasTheCrl) {
  // The fleet revokes the planner's certificate and issues it a new one (same subject, so the
  // bundle's permissions still grant it); the old certificate and key are the attacker's.
  const fs::path fleet_keys = scratch / "after-revoke";
  fs::remove_all(fleet_keys);
  fs::copy(keys, fleet_keys, fs::copy_options::recursive);
  const fs::path stolen = scratch / "stolen-tpu";
  fs::create_directories(stolen);
  fs::copy_file(security::hostCertificatePath(keys, "tpu"), stolen / "tpu.cert.pem",
                fs::copy_options::overwrite_existing);
  fs::copy_file(security::hostKeyPath(keys, "tpu"), stolen / "tpu.key.pem",
                fs::copy_options::overwrite_existing);
  security::revokeHost(fleet_keys, "tpu");
  security::issueHost(fleet_keys, options("tpu"));

  const fs::path bundle = scratch / "idle_r1";
  Fleet f{agent(bundle, "r1", 219, true, fleet_keys), agent(bundle, "r2", 219, true, fleet_keys),
          agent(bundle, "tpu", 219, true, fleet_keys)};
  ASSERT_TRUE(ready(*f.r1, "r1")) << f.r1->errText();
  ASSERT_TRUE(ready(*f.r2, "r2")) << f.r2->errText();
  ASSERT_TRUE(ready(*f.tpu, "tpu")) << f.tpu->errText();
  const ChannelTarget t = target(bundle, "r1");
  dds::ParticipantSecurity old = credentials(bundle, "tpu");
  old.identity_certificate = (stolen / "tpu.cert.pem").string();
  old.private_key = (stolen / "tpu.key.pem").string();
  old.identity_crl.clear();  // The attacker's own copy has no CRL; r1's has.
  auto p = participant(219, t, old);
  EXPECT_FALSE(commandR1(*p, t, *f.r1, "revoked"));
}

TEST_F(SecureAgents, ASecuredRobotOfAnOpenTypeJoinsByNameAndGetsWork) {
  const fs::path bundle = scratch / "join";
  ASSERT_TRUE(
      fs::exists(bundle / security::kSecurityFolder / security::kPermissionsFolder / "t7.p7s"));
  ChildProcess t7(kCanopy,
                  {"agent", bundle.string(), "--robot-type", "Worker", "--name", "t7", "--domain",
                   "218", "--plugin", kPlugin, "--lease", "1s", "--secure", keys.string()});
  ASSERT_TRUE(ready(t7, "t7")) << t7.errText();
  auto tpu = agent(bundle, "tpu", 218);
  ASSERT_TRUE(ready(*tpu, "tpu")) << tpu->errText();
  EXPECT_TRUE(t7.waitForLine("work start job", kStart)) << t7.errText() << tpu->errText();
  // A name without a certificate of the type is refused before it meets anyone.
  ChildProcess t8(kCanopy, {"agent", bundle.string(), "--robot-type", "Worker", "--name", "t8",
                            "--domain", "218", "--secure", keys.string()});
  EXPECT_EQ(t8.wait(20s), 2);
  EXPECT_NE(t8.errText().find("refused: no permissions document for `t8`"), std::string::npos)
      << t8.errText();
}

/// An agent of `bundle` for r1 with `secure_dir` exits 2 before it is ready, saying `why`.
void expectRefusedAtStart(const fs::path& bundle, const fs::path& secure_dir,
                          const std::string& why) {
  ChildProcess p(kCanopy, {"agent", bundle.string(), "--host", "r1", "--domain", "216", "--secure",
                           secure_dir.string()});
  EXPECT_EQ(p.wait(20s), 2) << p.errText();
  EXPECT_NE(p.errText().find("canopy-agent[r1]: refused: "), std::string::npos) << p.errText();
  EXPECT_NE(p.errText().find(why), std::string::npos) << p.errText();
  EXPECT_EQ(p.count("canopy-agent: ready host=r1"), 0);
}

TEST_F(SecureAgents, ExpiredRevokedTamperedAndMissingInputsStopTheAgent) {
  const fs::path bundle = scratch / "idle_r1";
  auto copy_keys = [](const std::string& name) {
    const fs::path dir = scratch / name;
    fs::remove_all(dir);
    fs::copy(keys, dir, fs::copy_options::recursive);
    return dir;
  };
  const fs::path missing = copy_keys("missing");
  fs::remove(security::hostCertificatePath(missing, "r1"));
  expectRefusedAtStart(bundle, missing, "no certificate for `r1`");

  const fs::path expired = copy_keys("expired");
  fs::remove(security::hostCertificatePath(expired, "r1"));
  security::issueHost(expired, options("r1", {}, -1h, -48h));
  expectRefusedAtStart(bundle, expired, "the certificate expired on");

  const fs::path revoked = copy_keys("revoked");
  const std::string cert = readFile(security::hostCertificatePath(revoked, "r1"));
  const std::string key = readFile(security::hostKeyPath(revoked, "r1"));
  security::revokeHost(revoked, "r1");
  std::ofstream(security::hostCertificatePath(revoked, "r1")) << cert;
  std::ofstream(security::hostKeyPath(revoked, "r1")) << key;
  expectRefusedAtStart(bundle, revoked, "the certificate is revoked");

  const fs::path tampered = scratch / "tampered";
  fs::remove_all(tampered);
  fs::copy(bundle, tampered, fs::copy_options::recursive);
  const fs::path permissions =
      tampered / security::kSecurityFolder / security::kPermissionsFolder / "r1.p7s";
  std::string text = readFile(permissions);
  const auto at = text.find("<topic>/r1/");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 11, "<topic>/r*/");
  std::ofstream(permissions) << text;
  expectRefusedAtStart(tampered, keys,
                       "r1.p7s: the signature does not verify against the fleet CA");
}

}  // namespace

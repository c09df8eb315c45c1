// What an agent refuses before it makes a secured participant: every message of
// docs/security.md's refusal table, from real files in a scratch keys directory.

#include "canopy/security/startup_check.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "canopy/security/keys.h"
#include "canopy/security/secure_bundle.h"
#include "canopy/security/smime.h"
#include "issue_options.h"

namespace {

namespace fs = std::filesystem;
using namespace canopy::security;
using namespace std::chrono_literals;

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

/// A grant for `id` as the generator writes it (only the subject and validity matter here).
std::string grantFor(const Identity& id) {
  return "<dds><permissions><grant name=\"" + id.name + "\">\n<subject_name>" + id.subject +
         "</subject_name>\n<validity><not_before>" + id.not_before + "</not_before><not_after>" +
         id.not_after + "</not_after></validity></grant></permissions></dds>\n";
}

class StartupCheck : public ::testing::Test {
 protected:
  void SetUp() override {
    keys_ = fs::temp_directory_path() /
            ("canopy-startup-" + std::to_string(getpid()) + "-" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(keys_);
    initFleet(keys_);
    bundle_ = keys_ / "bundle";
    write(bundle_ / kSecurityFolder / kGovernanceFile, signDocument(keys_, "<dds/>\n"));
  }
  void TearDown() override { fs::remove_all(keys_); }

  void permit(const Identity& id) {
    write(bundle_ / kSecurityFolder / kPermissionsFolder / (id.name + ".p7s"),
          signDocument(keys_, grantFor(id)));
  }
  /// The refusal message for `host`, or empty when the checks pass.
  std::string refusal(const std::string& host, const std::string& type = {}) {
    try {
      checkHostSecurity(findHostSecurityFiles(keys_, bundle_, host), host, type);
    } catch (const SecurityError& e) {
      return e.what();
    }
    return {};
  }

  fs::path keys_, bundle_;
};

TEST_F(StartupCheck, AValidHostPasses) {
  permit(issueHost(keys_, options("r1")));
  EXPECT_EQ(refusal("r1"), "");
  permit(issueHost(keys_, options("t7", "Worker")));
  EXPECT_EQ(refusal("t7", "Worker"), "");
}

TEST_F(StartupCheck, AMissingCertificateIsRefused) {
  Identity nobody;
  nobody.name = "r1";
  permit(nobody);
  EXPECT_NE(refusal("r1").find("no certificate for `r1`"), std::string::npos) << refusal("r1");
}

TEST_F(StartupCheck, MissingPermissionsAreRefused) {
  issueHost(keys_, options("r1"));
  EXPECT_NE(refusal("r1").find("no permissions document for `r1`"), std::string::npos);
}

TEST_F(StartupCheck, AnExpiredCertificateIsRefused) {
  permit(issueHost(keys_, options("r1", {}, -1h, -48h)));
  EXPECT_NE(refusal("r1").find("the certificate expired on"), std::string::npos) << refusal("r1");
}

TEST_F(StartupCheck, ARevokedCertificateIsRefused) {
  const Identity id = issueHost(keys_, options("r1"));
  permit(id);
  const fs::path saved = keys_ / "saved";
  fs::create_directories(saved);
  fs::copy(hostCertificatePath(keys_, "r1"), saved / "r1.cert.pem");
  fs::copy(hostKeyPath(keys_, "r1"), saved / "r1.key.pem");
  revokeHost(keys_, "r1");
  // The revoked files are still on the robot.
  fs::copy(saved / "r1.cert.pem", hostCertificatePath(keys_, "r1"));
  fs::copy(saved / "r1.key.pem", hostKeyPath(keys_, "r1"));
  EXPECT_NE(refusal("r1").find("the certificate is revoked"), std::string::npos) << refusal("r1");
}

TEST_F(StartupCheck, AnotherHostsCertificateIsRefused) {
  const Identity r1 = issueHost(keys_, options("r1"));
  permit(r1);
  Identity tpu = r1;
  tpu.name = "tpu";
  tpu.subject = "CN=tpu,O=canopy fleet";
  permit(tpu);
  fs::copy(hostCertificatePath(keys_, "r1"), hostCertificatePath(keys_, "tpu"));
  fs::copy(hostKeyPath(keys_, "r1"), hostKeyPath(keys_, "tpu"));
  EXPECT_EQ(refusal("tpu"), hostCertificatePath(keys_, "tpu").string() +
                                ": the certificate is `r1`'s (CN=r1,O=canopy fleet), not `tpu`'s");
}

TEST_F(StartupCheck, AJoinersCertificateOfAnotherTypeIsRefused) {
  permit(issueHost(keys_, options("t7", "Worker")));
  EXPECT_NE(refusal("t7", "Carrier").find("is not for a robot of type Carrier"), std::string::npos);
  EXPECT_NE(refusal("t7").find("is for a joining robot of type Worker"), std::string::npos);
}

TEST_F(StartupCheck, AnObserversCertificateIsRefused) {
  IssueOptions o = options("monitor");
  o.observer = true;
  permit(issueHost(keys_, o));
  EXPECT_NE(refusal("monitor").find("the certificate is an observer's"), std::string::npos);
  const HostSecurityFiles files = findHostSecurityFiles(keys_, bundle_, "monitor");
  EXPECT_NO_THROW(checkObserverSecurity(files, "monitor"));
  permit(issueHost(keys_, options("r1")));
  EXPECT_THROW(checkObserverSecurity(findHostSecurityFiles(keys_, bundle_, "r1"), "r1"),
               SecurityError);
}

TEST_F(StartupCheck, ACertificateOfAnotherCaIsRefused) {
  const fs::path other = keys_ / "other";
  initFleet(other);
  const Identity id = issueHost(other, options("r1"));
  permit(id);
  fs::create_directories(keys_ / kHostsFolder);
  fs::copy(hostCertificatePath(other, "r1"), hostCertificatePath(keys_, "r1"));
  fs::copy(hostKeyPath(other, "r1"), hostKeyPath(keys_, "r1"));
  EXPECT_NE(refusal("r1").find("is not signed by the fleet CA"), std::string::npos)
      << refusal("r1");
}

TEST_F(StartupCheck, AKeyOfAnotherCertificateIsRefused) {
  permit(issueHost(keys_, options("r1")));
  issueHost(keys_, options("r2"));
  fs::copy(hostKeyPath(keys_, "r2"), hostKeyPath(keys_, "r1"),
           fs::copy_options::overwrite_existing);
  EXPECT_NE(refusal("r1").find("the private key does not belong to the certificate"),
            std::string::npos);
}

TEST_F(StartupCheck, TamperedPermissionsAreRefused) {
  const Identity id = issueHost(keys_, options("r1"));
  permit(id);
  const fs::path file = bundle_ / kSecurityFolder / kPermissionsFolder / "r1.p7s";
  std::string text = read(file);
  text.replace(text.find("<grant name=\"r1\">"), 17, "<grant name=\"r2\">");
  write(file, text);
  EXPECT_NE(refusal("r1").find("r1.p7s: the signature does not verify against the fleet CA"),
            std::string::npos)
      << refusal("r1");
}

TEST_F(StartupCheck, TamperedGovernanceIsRefused) {
  permit(issueHost(keys_, options("r1")));
  const fs::path file = bundle_ / kSecurityFolder / kGovernanceFile;
  std::string text = read(file);
  text.replace(text.find("<dds/>"), 6, "<dds >");
  write(file, text);
  EXPECT_NE(refusal("r1").find("governance.p7s: the signature does not verify"), std::string::npos);
}

TEST_F(StartupCheck, PermissionsWithoutAGrantForTheCertificateAreRefused) {
  const Identity id = issueHost(keys_, options("r1"));
  Identity other = id;
  other.subject = "CN=r1,O=another fleet";
  permit(other);
  EXPECT_NE(refusal("r1").find("no grant for the certificate's subject CN=r1,O=canopy fleet"),
            std::string::npos);
}

}  // namespace

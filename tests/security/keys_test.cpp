// The keys directory: a CA, host certificates with the subject the permissions name, 0600 keys,
// a CRL that grows on revoke, and the S/MIME signature DDS Security reads.

#include "canopy/security/keys.h"

#include <gtest/gtest.h>
#include <openssl/pem.h>
#include <openssl/x509.h>
#include <sys/stat.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "canopy/security/smime.h"
#include "issue_options.h"

namespace {

namespace fs = std::filesystem;
using namespace canopy::security;

class Keys : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("canopy-keys-" + std::to_string(getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    initFleet(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

unsigned modeOf(const fs::path& p) {
  struct stat st {};
  EXPECT_EQ(stat(p.c_str(), &st), 0) << p;
  return st.st_mode & 0777;
}

int revokedCount(const fs::path& crl_file) {
  FILE* f = fopen(crl_file.c_str(), "r");
  X509_CRL* crl = PEM_read_X509_CRL(f, nullptr, nullptr, nullptr);
  fclose(f);
  EXPECT_NE(crl, nullptr);
  // An empty list has no stack at all: -1.
  const int n = std::max(0, sk_X509_REVOKED_num(X509_CRL_get_REVOKED(crl)));
  X509_CRL_free(crl);
  return n;
}

TEST_F(Keys, InitWritesACaWithAPrivateKeyOnlyTheOwnerReads) {
  EXPECT_EQ(modeOf(dir_ / kCaKeyFile), 0600u);
  EXPECT_TRUE(fs::exists(dir_ / kCaCertFile));
  EXPECT_EQ(revokedCount(dir_ / kCrlFile), 0);
  EXPECT_EQ(readIdentity(dir_ / kCaCertFile).subject, "CN=canopy fleet CA,O=canopy fleet");
  EXPECT_THROW(initFleet(dir_), SecurityError);
}

TEST_F(Keys, IssueNamesTheHostAndAJoiningRobotsType) {
  const Identity r1 = issueHost(dir_, options("r1"));
  EXPECT_EQ(r1.subject, "CN=r1,O=canopy fleet");
  EXPECT_EQ(r1.name, "r1");
  EXPECT_TRUE(r1.robot_type.empty());
  EXPECT_EQ(modeOf(hostKeyPath(dir_, "r1")), 0600u);
  const Identity t7 = issueHost(dir_, options("t7", "Turtle"));
  EXPECT_EQ(t7.subject, "CN=t7,OU=Turtle,O=canopy fleet");
  EXPECT_EQ(t7.robot_type, "Turtle");
  IssueOptions monitor_options = options("monitor");
  monitor_options.observer = true;
  const Identity monitor = issueHost(dir_, monitor_options);
  EXPECT_EQ(monitor.subject, "CN=monitor,OU=canopy observer,O=canopy fleet");
  EXPECT_TRUE(monitor.observer);
  EXPECT_TRUE(monitor.robot_type.empty());
  EXPECT_EQ(listHosts(dir_), (std::vector<Identity>{monitor, r1, t7}));
  EXPECT_NE(r1.serial, t7.serial);
}

TEST_F(Keys, IssueRefusesASecondCertificateAndBadNames) {
  issueHost(dir_, options("r1"));
  EXPECT_THROW(issueHost(dir_, options("r1")), SecurityError);
  EXPECT_THROW(issueHost(dir_, options("r/1")), SecurityError);
  EXPECT_THROW(issueHost(dir_, options("1r")), SecurityError);
  EXPECT_THROW(issueHost(fs::temp_directory_path() / "canopy-no-such-keys", options("r1")),
               SecurityError);
}

TEST_F(Keys, RevokeAddsToTheCrlAndFreesTheName) {
  const Identity first = issueHost(dir_, options("r1"));
  issueHost(dir_, options("r2"));
  EXPECT_EQ(revokeHost(dir_, "r1").serial, first.serial);
  EXPECT_EQ(revokedCount(dir_ / kCrlFile), 1);
  EXPECT_FALSE(fs::exists(hostKeyPath(dir_, "r1")));
  EXPECT_TRUE(fs::exists(dir_ / kRevokedFolder / ("r1-" + first.serial + ".cert.pem")));
  revokeHost(dir_, "r2");
  EXPECT_EQ(revokedCount(dir_ / kCrlFile), 2);  // The first entry is kept.
  EXPECT_NE(issueHost(dir_, options("r1")).serial, first.serial);
  EXPECT_THROW(revokeHost(dir_, "r9"), SecurityError);
}

TEST_F(Keys, SignedDocumentsVerifyAndATamperedOneDoesNot) {
  const std::string text = "<dds>\n  <permissions/>\n</dds>\n";
  const std::string signed_text = signDocument(dir_, text);
  EXPECT_NE(signed_text.find("application/x-pkcs7-signature"), std::string::npos);
  EXPECT_EQ(verifyDocument(signed_text, dir_ / kCaCertFile), text);

  std::string tampered = signed_text;
  tampered.replace(tampered.find("<permissions/>"), 14, "<permissions!>");
  EXPECT_THROW(verifyDocument(tampered, dir_ / kCaCertFile), SecurityError);

  const fs::path other = dir_ / "other";
  initFleet(other);
  EXPECT_THROW(verifyDocument(signDocument(other, text), dir_ / kCaCertFile), SecurityError);
  EXPECT_THROW(verifyDocument(text, dir_ / kCaCertFile), SecurityError);
}

}  // namespace

#include "canopy/security/keys.h"

#include <fmt/format.h>
#include <openssl/rand.h>
#include <openssl/x509v3.h>

#include <algorithm>

#include "canopy/format/channel_names.h"
#include "openssl_util.h"

namespace canopy::security {

using namespace detail;
namespace fs = std::filesystem;

namespace {

constexpr unsigned kPrivateMode = 0600;
constexpr unsigned kPublicMode = 0644;

Key newKey() {
  // P-256: the curve Fast DDS 2.9's PKI-DH signs and agrees keys with.
  Key key(EVP_PKEY_Q_keygen(nullptr, nullptr, "EC", "P-256"));
  if (!key) fail("cannot make an ECDSA P-256 key");
  return key;
}

/// A random positive 127-bit serial number.
void setRandomSerial(X509* cert) {
  unsigned char bytes[16];
  if (RAND_bytes(bytes, sizeof bytes) != 1) fail("no random bytes for a serial number");
  bytes[0] &= 0x7f;
  bytes[0] |= 0x01;
  BIGNUM* bn = BN_bin2bn(bytes, sizeof bytes, nullptr);
  const bool ok = bn != nullptr && BN_to_ASN1_INTEGER(bn, X509_get_serialNumber(cert)) != nullptr;
  BN_free(bn);
  if (!ok) fail("cannot set a serial number");
}

void addExtension(X509* cert, X509* issuer, int nid, const char* value) {
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, issuer, cert, nullptr, nullptr, 0);
  X509_EXTENSION* extension = X509V3_EXT_conf_nid(nullptr, &ctx, nid, value);
  const bool ok = extension != nullptr && X509_add_ext(cert, extension, -1) == 1;
  X509_EXTENSION_free(extension);
  if (!ok) fail(fmt::format("cannot add the certificate extension {}", value));
}

void addEntry(X509_NAME* name, const char* field, const std::string& value) {
  if (X509_NAME_add_entry_by_txt(name, field, MBSTRING_UTF8,
                                 reinterpret_cast<const unsigned char*>(value.c_str()), -1, -1,
                                 0) != 1) {
    fail(fmt::format("cannot put {}={} in a subject", field, value));
  }
}

std::string serialHex(const ASN1_INTEGER* serial) {
  BIGNUM* bn = ASN1_INTEGER_to_BN(serial, nullptr);
  char* hex = bn ? BN_bn2hex(bn) : nullptr;
  std::string out = hex ? hex : "";
  OPENSSL_free(hex);
  BN_free(bn);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

Identity identityOf(X509* cert) {
  const X509_NAME* subject = X509_get_subject_name(cert);
  Identity id;
  id.name = subjectEntry(subject, NID_commonName);
  id.robot_type = subjectEntry(subject, NID_organizationalUnitName);
  if (id.robot_type == kObserverUnit) {
    id.observer = true;
    id.robot_type.clear();
  }
  id.subject = rfc2253(subject);
  id.not_before = isoTime(X509_get0_notBefore(cert));
  id.not_after = isoTime(X509_get0_notAfter(cert));
  id.serial = serialHex(X509_get0_serialNumber(cert));
  return id;
}

struct FleetCa {
  Cert cert;
  Key key;
};

FleetCa loadCa(const fs::path& dir) {
  if (!fs::exists(dir / kCaCertFile)) {
    throw SecurityError(fmt::format("{}: no fleet CA here (make one with `canopy keys init {}`)",
                                    dir.string(), dir.string()));
  }
  return {readCertificate(dir / kCaCertFile), readPrivateKey(dir / kCaKeyFile)};
}

/// Signs a CRL for `revoked` (serial and revocation time, kept from the previous list).
void writeCrl(const fs::path& dir, const FleetCa& ca, const std::vector<Crl>& previous,
              const X509* newly_revoked) {
  Crl crl(X509_CRL_new());
  if (!crl || X509_CRL_set_version(crl.get(), X509_CRL_VERSION_2) != 1 ||
      X509_CRL_set_issuer_name(crl.get(), X509_get_subject_name(ca.cert.get())) != 1) {
    fail("cannot make a CRL");
  }
  for (const Crl& old : previous) {
    STACK_OF(X509_REVOKED)* entries = X509_CRL_get_REVOKED(old.get());
    for (int i = 0; i < sk_X509_REVOKED_num(entries); ++i) {
      X509_REVOKED* copy = X509_REVOKED_dup(sk_X509_REVOKED_value(entries, i));
      if (!copy || X509_CRL_add0_revoked(crl.get(), copy) != 1) fail("cannot copy a CRL entry");
    }
  }
  ASN1_TIME* now = X509_gmtime_adj(nullptr, 0);
  if (newly_revoked) {
    X509_REVOKED* entry = X509_REVOKED_new();
    const bool ok =
        entry != nullptr &&
        X509_REVOKED_set_serialNumber(
            entry, const_cast<ASN1_INTEGER*>(X509_get0_serialNumber(newly_revoked))) == 1 &&
        X509_REVOKED_set_revocationDate(entry, now) == 1 &&
        X509_CRL_add0_revoked(crl.get(), entry) == 1;
    if (!ok) {
      X509_REVOKED_free(entry);
      ASN1_TIME_free(now);
      fail("cannot add a CRL entry");
    }
  }
  // The next update is the CA's own expiry: OpenSSL (and Fast DDS) refuse every certificate
  // when the list has expired, and a fleet without a CRL server re-signs only on `revoke`.
  const bool ok = X509_CRL_set1_lastUpdate(crl.get(), now) == 1 &&
                  X509_CRL_set1_nextUpdate(crl.get(), X509_get0_notAfter(ca.cert.get())) == 1 &&
                  X509_CRL_sort(crl.get()) == 1 &&
                  X509_CRL_sign(crl.get(), ca.key.get(), EVP_sha256()) > 0;
  ASN1_TIME_free(now);
  if (!ok) fail("cannot sign the CRL");
  writeText(dir / kCrlFile, pemOf(crl.get()), kPublicMode);
}

void checkName(std::string_view what, const std::string& name) {
  const std::string reason = format::invalidTopicTokenReason(name);
  if (!reason.empty()) throw SecurityError(fmt::format("{} `{}`: {}", what, name, reason));
}

}  // namespace

fs::path hostCertificatePath(const fs::path& dir, std::string_view name) {
  return dir / kHostsFolder / (std::string(name) + ".cert.pem");
}

fs::path hostKeyPath(const fs::path& dir, std::string_view name) {
  return dir / kHostsFolder / (std::string(name) + ".key.pem");
}

Identity initFleet(const fs::path& dir, const FleetOptions& options) {
  if (fs::exists(dir / kCaKeyFile) || fs::exists(dir / kCaCertFile)) {
    throw SecurityError(
        fmt::format("{}: a fleet CA is already here; a second one would make every issued "
                    "certificate useless",
                    dir.string()));
  }
  if (options.days < 1) throw SecurityError("the CA must be valid for at least one day");
  FleetCa ca{Cert(X509_new()), newKey()};
  X509* cert = ca.cert.get();
  X509_NAME* name = X509_get_subject_name(cert);
  addEntry(name, "O", options.organization);
  addEntry(name, "CN", options.organization + " CA");
  const long seconds = static_cast<long>(options.days) * 24 * 3600;
  if (X509_set_version(cert, X509_VERSION_3) != 1 || X509_set_issuer_name(cert, name) != 1 ||
      !X509_gmtime_adj(X509_getm_notBefore(cert), 0) ||
      !X509_gmtime_adj(X509_getm_notAfter(cert), seconds) ||
      X509_set_pubkey(cert, ca.key.get()) != 1) {
    fail("cannot make the CA certificate");
  }
  setRandomSerial(cert);
  addExtension(cert, cert, NID_basic_constraints, "critical,CA:TRUE");
  addExtension(cert, cert, NID_key_usage, "critical,keyCertSign,cRLSign,digitalSignature");
  addExtension(cert, cert, NID_subject_key_identifier, "hash");
  if (X509_sign(cert, ca.key.get(), EVP_sha256()) <= 0) fail("cannot sign the CA certificate");
  std::error_code ec;
  fs::create_directories(dir / kHostsFolder, ec);
  if (ec) throw SecurityError(fmt::format("{}: {}", dir.string(), ec.message()));
  writeText(dir / kCaKeyFile, privatePemOf(ca.key.get()), kPrivateMode);
  writeText(dir / kCaCertFile, pemOf(cert), kPublicMode);
  writeCrl(dir, ca, {}, nullptr);
  return identityOf(cert);
}

Identity issueHost(const fs::path& dir, const IssueOptions& options) {
  checkName("host name", options.name);
  if (!options.robot_type.empty()) checkName("robot type", options.robot_type);
  if (options.observer && !options.robot_type.empty()) {
    throw SecurityError("an observer is not a robot: give no robot type");
  }
  if (options.valid_for <= options.not_before_offset) {
    throw SecurityError("a certificate must be valid for some time");
  }
  FleetCa ca = loadCa(dir);
  const fs::path cert_path = hostCertificatePath(dir, options.name);
  if (fs::exists(cert_path)) {
    throw SecurityError(fmt::format(
        "{}: `{}` has a certificate already; revoke it first (`canopy keys revoke {} --host {}`)",
        cert_path.string(), options.name, dir.string(), options.name));
  }
  Key key = newKey();
  Cert cert(X509_new());
  X509_NAME* name = X509_get_subject_name(cert.get());
  addEntry(name, "O", subjectEntry(X509_get_subject_name(ca.cert.get()), NID_organizationName));
  if (!options.robot_type.empty()) addEntry(name, "OU", options.robot_type);
  if (options.observer) addEntry(name, "OU", std::string(kObserverUnit));
  addEntry(name, "CN", options.name);
  if (X509_set_version(cert.get(), X509_VERSION_3) != 1 ||
      X509_set_issuer_name(cert.get(), X509_get_subject_name(ca.cert.get())) != 1 ||
      !X509_gmtime_adj(X509_getm_notBefore(cert.get()), options.not_before_offset.count()) ||
      !X509_gmtime_adj(X509_getm_notAfter(cert.get()), options.valid_for.count()) ||
      X509_set_pubkey(cert.get(), key.get()) != 1) {
    fail("cannot make the host certificate");
  }
  setRandomSerial(cert.get());
  addExtension(cert.get(), ca.cert.get(), NID_basic_constraints, "critical,CA:FALSE");
  addExtension(cert.get(), ca.cert.get(), NID_key_usage, "critical,digitalSignature,keyAgreement");
  addExtension(cert.get(), ca.cert.get(), NID_authority_key_identifier, "keyid:always");
  if (X509_sign(cert.get(), ca.key.get(), EVP_sha256()) <= 0) {
    fail("cannot sign the host certificate");
  }
  writeText(hostKeyPath(dir, options.name), privatePemOf(key.get()), kPrivateMode);
  writeText(cert_path, pemOf(cert.get()), kPublicMode);
  return identityOf(cert.get());
}

Identity revokeHost(const fs::path& dir, std::string_view name) {
  FleetCa ca = loadCa(dir);
  const fs::path cert_path = hostCertificatePath(dir, name);
  if (!fs::exists(cert_path)) {
    throw SecurityError(fmt::format("{}: `{}` has no certificate to revoke", cert_path.string(),
                                    std::string(name)));
  }
  Cert cert = readCertificate(cert_path);
  std::vector<Crl> previous;
  if (fs::exists(dir / kCrlFile)) previous.push_back(readCrl(dir / kCrlFile));
  writeCrl(dir, ca, previous, cert.get());
  const Identity id = identityOf(cert.get());
  const fs::path retired = dir / kRevokedFolder / fmt::format("{}-{}.cert.pem", name, id.serial);
  writeText(retired, pemOf(cert.get()), kPublicMode);
  std::error_code ec;
  fs::remove(cert_path, ec);
  fs::remove(hostKeyPath(dir, name), ec);
  return id;
}

std::vector<Identity> listHosts(const fs::path& dir) {
  std::vector<Identity> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir / kHostsFolder, ec)) {
    const std::string file = entry.path().filename().string();
    if (file.size() > 9 && file.ends_with(".cert.pem")) out.push_back(readIdentity(entry.path()));
  }
  std::sort(out.begin(), out.end(),
            [](const Identity& a, const Identity& b) { return a.name < b.name; });
  return out;
}

Identity readIdentity(const fs::path& certificate) {
  Cert cert = readCertificate(certificate);
  return identityOf(cert.get());
}

}  // namespace canopy::security

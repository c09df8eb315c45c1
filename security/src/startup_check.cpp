#include "canopy/security/startup_check.h"

#include <fmt/format.h>

#include <regex>

#include "canopy/security/keys.h"
#include "canopy/security/secure_bundle.h"
#include "canopy/security/smime.h"
#include "openssl_util.h"

namespace canopy::security {

using namespace detail;
namespace fs = std::filesystem;

namespace {

/// The first of `candidates` that exists; throws naming `what` and where it looked.
fs::path firstExisting(std::string_view what, const std::vector<fs::path>& candidates) {
  for (const fs::path& p : candidates) {
    if (fs::exists(p)) return p;
  }
  std::string looked;
  for (const fs::path& p : candidates) looked += (looked.empty() ? "" : ", ") + p.string();
  throw SecurityError(fmt::format("no {} (looked for {})", what, looked));
}

/// The certificate's verification at `now` against the CA and the CRL; the error's message.
void verifyChain(X509* cert, const HostSecurityFiles& files, std::time_t now) {
  Cert ca = readCertificate(files.ca_certificate);
  Store store(X509_STORE_new());
  if (!store || X509_STORE_add_cert(store.get(), ca.get()) != 1) fail("cannot make a CA store");
  unsigned long flags = X509_V_FLAG_X509_STRICT;
  if (!files.crl.empty()) {
    Crl crl = readCrl(files.crl);
    if (X509_CRL_verify(crl.get(), X509_get0_pubkey(ca.get())) != 1) {
      ERR_clear_error();
      throw SecurityError(fmt::format("{}: the CRL is not signed by the fleet CA {}",
                                      files.crl.string(), files.ca_certificate.string()));
    }
    if (X509_STORE_add_crl(store.get(), crl.get()) != 1) fail("cannot add the CRL");
    flags |= X509_V_FLAG_CRL_CHECK;
  }
  StoreContext ctx(X509_STORE_CTX_new());
  if (!ctx || X509_STORE_CTX_init(ctx.get(), store.get(), cert, nullptr) != 1) {
    fail("cannot verify a certificate");
  }
  X509_STORE_CTX_set_flags(ctx.get(), flags);
  X509_STORE_CTX_set_time(ctx.get(), 0, now);
  if (X509_verify_cert(ctx.get()) == 1) return;
  const int error = X509_STORE_CTX_get_error(ctx.get());
  ERR_clear_error();
  const std::string cert_file = files.certificate.string();
  switch (error) {
    case X509_V_ERR_CERT_HAS_EXPIRED:
      throw SecurityError(fmt::format("{}: the certificate expired on {} UTC; issue a new one",
                                      cert_file, isoTime(X509_get0_notAfter(cert))));
    case X509_V_ERR_CERT_NOT_YET_VALID:
      throw SecurityError(fmt::format("{}: the certificate is not valid before {} UTC", cert_file,
                                      isoTime(X509_get0_notBefore(cert))));
    case X509_V_ERR_CERT_REVOKED:
      throw SecurityError(
          fmt::format("{}: the certificate is revoked ({})", cert_file, files.crl.string()));
    case X509_V_ERR_CRL_HAS_EXPIRED:
      throw SecurityError(fmt::format("{}: the CRL has expired", files.crl.string()));
    case X509_V_ERR_UNABLE_TO_GET_ISSUER_CERT_LOCALLY:
    case X509_V_ERR_CERT_SIGNATURE_FAILURE:
      throw SecurityError(fmt::format("{}: the certificate is not signed by the fleet CA {}",
                                      cert_file, files.ca_certificate.string()));
    default:
      throw SecurityError(fmt::format("{}: the certificate does not verify: {}", cert_file,
                                      X509_verify_cert_error_string(error)));
  }
}

/// The permissions' grant for `subject`, and its validity, from the signed document's text.
struct GrantFound {
  bool found = false;
  std::string not_before, not_after;
};

GrantFound findGrant(const std::string& xml, const std::string& subject) {
  // The documents are the generator's (policy.cpp): one grant, its subject and validity on
  // their own lines. A hand-written one is read the same way by the same elements.
  static const std::regex kGrant(
      R"(<subject_name>\s*([^<]*?)\s*</subject_name>\s*<validity>\s*<not_before>([^<]*)</not_before>\s*<not_after>([^<]*)</not_after>)");
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), kGrant); it != std::sregex_iterator();
       ++it) {
    std::string text = (*it)[1].str();
    for (auto [from, to] : {std::pair{"&amp;", "&"}, {"&lt;", "<"}, {"&gt;", ">"}}) {
      for (auto pos = text.find(from); pos != std::string::npos; pos = text.find(from, pos + 1)) {
        text.replace(pos, std::string_view(from).size(), to);
      }
    }
    if (text == subject) return {true, (*it)[2].str(), (*it)[3].str()};
  }
  return {};
}

std::string isoNow(std::time_t now) {
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%S", &tm);
  return buffer;
}

}  // namespace

HostSecurityFiles findHostSecurityFiles(const fs::path& secure_dir, const fs::path& bundle_dir,
                                        std::string_view host) {
  const fs::path bundle = bundle_dir / kSecurityFolder;
  const std::string permissions = std::string(host) + ".p7s";
  HostSecurityFiles f;
  f.ca_certificate =
      firstExisting("fleet CA certificate", {secure_dir / kCaCertFile, bundle / kCaCertFile});
  for (const fs::path& p : {secure_dir / kCrlFile, bundle / kCrlFile}) {
    if (fs::exists(p)) {
      f.crl = p;
      break;
    }
  }
  f.governance = firstExisting("governance document",
                               {secure_dir / kGovernanceFile, bundle / kGovernanceFile});
  f.permissions = firstExisting(
      fmt::format("permissions document for `{}` (compile with --secure after issuing its "
                  "certificate)",
                  host),
      {secure_dir / kPermissionsFolder / permissions, bundle / kPermissionsFolder / permissions});
  const std::string cert = std::string(host) + ".cert.pem";
  const std::string key = std::string(host) + ".key.pem";
  f.certificate = firstExisting(fmt::format("certificate for `{}`", host),
                                {secure_dir / kHostsFolder / cert, secure_dir / cert});
  f.private_key = firstExisting(fmt::format("private key for `{}`", host),
                                {secure_dir / kHostsFolder / key, secure_dir / key});
  return f;
}

namespace {

/// Everything but the certificate's role: chain, validity, CRL, key, signatures, the grant.
void checkFiles(const HostSecurityFiles& files, X509* cert, const Identity& id, std::time_t t) {
  verifyChain(cert, files, t);
  Key key = readPrivateKey(files.private_key);
  if (X509_check_private_key(cert, key.get()) != 1) {
    ERR_clear_error();
    throw SecurityError(fmt::format("{}: the private key does not belong to the certificate {}",
                                    files.private_key.string(), files.certificate.string()));
  }
  try {
    verifyDocument(readText(files.governance), files.ca_certificate);
  } catch (const SecurityError& e) {
    throw SecurityError(fmt::format("{}: {}", files.governance.string(), e.what()));
  }
  std::string permissions;
  try {
    permissions = verifyDocument(readText(files.permissions), files.ca_certificate);
  } catch (const SecurityError& e) {
    throw SecurityError(fmt::format("{}: {}", files.permissions.string(), e.what()));
  }
  const GrantFound grant = findGrant(permissions, id.subject);
  if (!grant.found) {
    throw SecurityError(
        fmt::format("{}: no grant for the certificate's subject {} (recompile "
                    "with --secure after issuing it)",
                    files.permissions.string(), id.subject));
  }
  const std::string iso = isoNow(t);
  if (iso < grant.not_before || iso > grant.not_after) {
    throw SecurityError(fmt::format("{}: the grant is valid from {} to {} UTC, not now ({})",
                                    files.permissions.string(), grant.not_before, grant.not_after,
                                    iso));
  }
}

/// The certificate of `files`, after checking it names `name`.
Cert namedCertificate(const HostSecurityFiles& files, std::string_view name, Identity& id) {
  Cert cert = readCertificate(files.certificate);
  id = readIdentity(files.certificate);
  if (id.name != name) {
    throw SecurityError(fmt::format("{}: the certificate is `{}`'s ({}), not `{}`'s",
                                    files.certificate.string(), id.name, id.subject, name));
  }
  return cert;
}

}  // namespace

void checkHostSecurity(const HostSecurityFiles& files, std::string_view host,
                       std::string_view robot_type, std::chrono::system_clock::time_point now) {
  Identity id;
  Cert cert = namedCertificate(files, host, id);
  if (id.observer) {
    throw SecurityError(
        fmt::format("{}: the certificate is an observer's ({}); an agent needs a "
                    "host's",
                    files.certificate.string(), id.subject));
  }
  if (id.robot_type != robot_type) {
    throw SecurityError(
        robot_type.empty()
            ? fmt::format("{}: the certificate is for a joining robot of type {}, not for the "
                          "named host `{}`",
                          files.certificate.string(), id.robot_type, host)
            : fmt::format("{}: the certificate is not for a robot of type {} ({})",
                          files.certificate.string(), robot_type, id.subject));
  }
  checkFiles(files, cert.get(), id, std::chrono::system_clock::to_time_t(now));
}

void checkObserverSecurity(const HostSecurityFiles& files, std::string_view name,
                           std::chrono::system_clock::time_point now) {
  Identity id;
  Cert cert = namedCertificate(files, name, id);
  if (!id.observer) {
    throw SecurityError(
        fmt::format("{}: the certificate is not an observer's ({}); issue one "
                    "with `canopy keys issue KEYS --observer {}`",
                    files.certificate.string(), id.subject, name));
  }
  checkFiles(files, cert.get(), id, std::chrono::system_clock::to_time_t(now));
}

}  // namespace canopy::security

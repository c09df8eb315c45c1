#pragma once

/// A fleet's keys directory (docs/security.md): one certificate authority that signs every
/// host's certificate, the certificate revocation list, and the governance and permissions
/// documents. Every key is ECDSA P-256 (Fast DDS's builtin.PKI-DH accepts it), every signature
/// ecdsa-with-SHA256; all of it through OpenSSL's libcrypto, never a shelled-out `openssl`.
///
///   DIR/ca.key.pem              the CA's private key (mode 0600)
///   DIR/ca.cert.pem             the CA's self-signed certificate (identity and permissions CA)
///   DIR/crl.pem                 the revocation list, signed by the CA
///   DIR/hosts/<name>.key.pem    a host's private key (mode 0600)
///   DIR/hosts/<name>.cert.pem   its certificate: CN=<name>, and OU=<type> for a joining robot,
///                               OU=canopy observer for an observer (a simulator's monitor)
///   DIR/revoked/<name>-<serial>.cert.pem   certificates `revokeHost` retired

#include <chrono>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace canopy::security {

/// Bad input or a failed OpenSSL call; what() is the whole message.
class SecurityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr std::string_view kCaKeyFile = "ca.key.pem";
inline constexpr std::string_view kCaCertFile = "ca.cert.pem";
inline constexpr std::string_view kCrlFile = "crl.pem";
inline constexpr std::string_view kHostsFolder = "hosts";
inline constexpr std::string_view kRevokedFolder = "revoked";
/// The OU of an observer's certificate; not a type name, so no robot type can collide with it.
inline constexpr std::string_view kObserverUnit = "canopy observer";

std::filesystem::path hostCertificatePath(const std::filesystem::path& dir, std::string_view name);
std::filesystem::path hostKeyPath(const std::filesystem::path& dir, std::string_view name);

/// What a host's certificate says, as the permissions need it.
struct Identity {
  std::string name;        ///< The subject's CN: the host, or a joining robot's name.
  std::string robot_type;  ///< The subject's OU: the open type a joining robot belongs to.
  bool observer = false;   ///< OU is kObserverUnit: it may only read telemetry.
  std::string subject;     ///< RFC 2253, exactly as Fast DDS prints it (X509_NAME_print_ex).
  std::string not_before;  ///< UTC, xs:dateTime without zone: `2026-12-21T06:00:00`.
  std::string not_after;
  std::string serial;  ///< Lower-case hex.
  friend bool operator==(const Identity&, const Identity&) = default;
};

struct FleetOptions {
  std::string organization = "canopy fleet";  ///< The subjects' O.
  int days = 3650;                            ///< The CA's validity.
};

/// Makes DIR (it must not hold a CA already): the CA's key and certificate, an empty CRL.
/// Returns the CA's identity.
Identity initFleet(const std::filesystem::path& dir, const FleetOptions& options = {});

struct IssueOptions {
  std::string name;        ///< A host of the program, or a joining robot's name.
  std::string robot_type;  ///< Set for a robot of an open type (`robot *: T`).
  bool observer = false;   ///< A participant that only reads `/sim_state` (`canopy sim`'s).
  /// The validity window, from now: [now + not_before_offset, now + valid_for].
  std::chrono::seconds valid_for = std::chrono::hours(24 * 365);
  std::chrono::seconds not_before_offset{0};
};

/// A new key and certificate for `options.name`, signed by DIR's CA. Refuses a name that has
/// a certificate (revoke it first) and names that are not one topic segment.
Identity issueHost(const std::filesystem::path& dir, const IssueOptions& options);

/// Adds `name`'s certificate to the CRL (re-signed), moves it to revoked/ and deletes its key.
/// Returns the revoked identity.
Identity revokeHost(const std::filesystem::path& dir, std::string_view name);

/// Every certificate in DIR/hosts, by name.
std::vector<Identity> listHosts(const std::filesystem::path& dir);

/// The identity a PEM certificate file states.
Identity readIdentity(const std::filesystem::path& certificate);

}  // namespace canopy::security

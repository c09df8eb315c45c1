#pragma once

/// `canopy compile --secure DIR` and `canopy check --secure DIR`: the bundle's security folder
/// (docs/security.md), signed with the keys directory's CA:
///
///   BUNDLE/security/ca.cert.pem              the fleet's CA certificate (a copy)
///   BUNDLE/security/crl.pem                  the CRL at compile time (a copy)
///   BUNDLE/security/governance.p7s           the governance document, S/MIME signed
///   BUNDLE/security/permissions/<host>.p7s   one permissions document per host, S/MIME signed

#include <filesystem>
#include <string>
#include <vector>

#include "canopy/security/policy.h"

namespace canopy::security {

inline constexpr std::string_view kSecurityFolder = "security";
inline constexpr std::string_view kGovernanceFile = "governance.p7s";
inline constexpr std::string_view kPermissionsFolder = "permissions";

/// The policy for `manifest_text` (manifest.json's bytes) and the certificates in `keys_dir`.
SecurityPolicy policyFor(const std::filesystem::path& keys_dir, const std::string& manifest_text);

/// Signs and writes the policy's documents under BUNDLE/security. Throws SecurityError.
void writeSecurityFolder(const std::filesystem::path& keys_dir, const SecurityPolicy& policy,
                         const std::filesystem::path& bundle_dir);

}  // namespace canopy::security

#include "canopy/security/secure_bundle.h"

#include <fmt/format.h>

#include "canopy/security/smime.h"
#include "openssl_util.h"

namespace canopy::security {

namespace fs = std::filesystem;

SecurityPolicy policyFor(const fs::path& keys_dir, const std::string& manifest_text) {
  if (!fs::exists(keys_dir / kCaCertFile)) {
    throw SecurityError(fmt::format("{}: no fleet CA here (make one with `canopy keys init {}`)",
                                    keys_dir.string(), keys_dir.string()));
  }
  const format::BundleManifest manifest = format::readManifest(manifest_text);
  return derivePolicy(manifest, format::sha256Hex(manifest_text), listHosts(keys_dir));
}

void writeSecurityFolder(const fs::path& keys_dir, const SecurityPolicy& policy,
                         const fs::path& bundle_dir) {
  const fs::path out = bundle_dir / kSecurityFolder;
  std::error_code ec;
  // A host dropped from the program must not keep the permissions of an older compilation.
  fs::remove_all(out / kPermissionsFolder, ec);
  detail::writeText(out / kCaCertFile, detail::readText(keys_dir / kCaCertFile), 0644);
  if (fs::exists(keys_dir / kCrlFile)) {
    detail::writeText(out / kCrlFile, detail::readText(keys_dir / kCrlFile), 0644);
  }
  detail::writeText(out / kGovernanceFile, signDocument(keys_dir, policy.governance), 0644);
  for (const PermissionsDocument& p : policy.permissions) {
    detail::writeText(out / kPermissionsFolder / (p.host + ".p7s"), signDocument(keys_dir, p.xml),
                      0644);
  }
}

}  // namespace canopy::security

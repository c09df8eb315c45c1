#pragma once

/// What an agent checks before it makes a secured participant (`canopy agent --secure DIR`):
/// Fast DDS only logs a bad certificate or permissions file and then discovers nobody, so the
/// agent verifies everything itself and refuses to start (exit 2) with the reason.

#include <chrono>
#include <filesystem>
#include <string>
#include <string_view>

namespace canopy::security {

/// The files of one host's secured participant.
struct HostSecurityFiles {
  std::filesystem::path ca_certificate;
  std::filesystem::path crl;  ///< Empty when there is none.
  std::filesystem::path governance;
  std::filesystem::path permissions;
  std::filesystem::path certificate;
  std::filesystem::path private_key;
};

/// Finds `host`'s files: each in DIR first (a keys directory, or a folder laid out like
/// BUNDLE/security with hosts/ beside it), then in BUNDLE/security. Throws SecurityError naming
/// the first file that is in neither.
HostSecurityFiles findHostSecurityFiles(const std::filesystem::path& secure_dir,
                                        const std::filesystem::path& bundle_dir,
                                        std::string_view host);

/// Checks, at `now`: the certificate chains to the CA, is within its validity and not revoked,
/// names `host` (and `robot_type` for a joining robot), matches the private key; governance and
/// permissions are signed by the CA; the permissions grant the certificate's subject and are
/// valid now. Throws SecurityError with the refusal message.
void checkHostSecurity(
    const HostSecurityFiles& files, std::string_view host, std::string_view robot_type,
    std::chrono::system_clock::time_point now = std::chrono::system_clock::now());

/// The same checks for an observer's files (`canopy keys issue --observer NAME`: the simulator's
/// telemetry reader): the certificate must be an observer's named `name`.
void checkObserverSecurity(
    const HostSecurityFiles& files, std::string_view name,
    std::chrono::system_clock::time_point now = std::chrono::system_clock::now());

}  // namespace canopy::security

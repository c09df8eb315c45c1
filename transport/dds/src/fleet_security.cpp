#include "canopy/dds/fleet_security.h"

#include "canopy/security/startup_check.h"

namespace canopy::dds {

namespace {

ParticipantSecurity fromFiles(const security::HostSecurityFiles& files) {
  ParticipantSecurity s;
  s.identity_ca = files.ca_certificate.string();
  s.identity_certificate = files.certificate.string();
  s.private_key = files.private_key.string();
  s.identity_crl = files.crl.string();
  s.governance = files.governance.string();
  s.permissions = files.permissions.string();
  return s;
}

}  // namespace

ParticipantSecurity hostSecurity(const std::filesystem::path& secure_dir,
                                 const std::filesystem::path& bundle_dir, std::string_view host,
                                 std::string_view robot_type) {
  const security::HostSecurityFiles files =
      security::findHostSecurityFiles(secure_dir, bundle_dir, host);
  security::checkHostSecurity(files, host, robot_type);
  return fromFiles(files);
}

ParticipantSecurity observerSecurity(const std::filesystem::path& secure_dir,
                                     const std::filesystem::path& bundle_dir,
                                     std::string_view observer) {
  const security::HostSecurityFiles files =
      security::findHostSecurityFiles(secure_dir, bundle_dir, observer);
  security::checkObserverSecurity(files, observer);
  return fromFiles(files);
}

}  // namespace canopy::dds

#pragma once

/// The DDS Security documents a bundle needs, derived from its manifest (docs/security.md):
/// a pure function from the manifest and the issued identities to XML text, so golden files
/// pin it. The rules:
///
///  - governance: one domain rule for domains 0-232: unauthenticated participants refused,
///    join access control on, discovery, liveliness and RTPS messages protected, every topic's
///    data and metadata encrypted, read and write access control on every topic;
///  - the planner may publish the command topic of every channel it is the client of and
///    subscribe its state and status topics;
///  - robot rN may subscribe the command topic and publish the state and status topics of each
///    channel it serves (all of them `/rN/...`), and publish and subscribe `/sim_state`;
///  - a robot of an open type T gets one grant per issued certificate of type T (the grant's
///    subject is the certificate's), its channels `~/x` becoming `/N/x`; the planner's grant
///    covers such channels with the pattern `/*/x/...`;
///  - an observer (a certificate issued with `observer`, e.g. `canopy sim`'s monitor) may only
///    subscribe `/sim_state`;
///  - everyone else: its presence topics (canopy/presence/...), as transport/dds/src/presence.cpp
///    makes them.
///
/// Channel topics are granted in the bundle's own partition only (`*bundle-<digest16>`), so a
/// certificate holder cannot use the permissions of one compilation with another.

#include <string>
#include <vector>

#include "canopy/format/bundle.h"
#include "canopy/security/keys.h"

namespace canopy::security {

/// A channel a host needs but the rules forbid, or a host without a certificate.
struct PolicyProblem {
  std::string host;
  std::string message;
  friend bool operator==(const PolicyProblem&, const PolicyProblem&) = default;
};

struct PermissionsDocument {
  std::string host;  ///< The host (or joining robot) the document is for.
  std::string xml;
};

struct SecurityPolicy {
  std::string governance;
  std::vector<PermissionsDocument> permissions;  ///< Manifest order, then joining robots by name.
  std::vector<PolicyProblem> problems;
};

/// The presence topics `host` writes and reads (dds/presence.h).
std::vector<std::string> presenceTopics(bool planner, const std::string& host);

/// The governance XML (the same for every bundle).
std::string governanceXml();

/// `digest` is the bundle digest (SHA-256 hex of manifest.json); `identities` the fleet's
/// certificates (listHosts). A host without an identity gets no document and a problem.
SecurityPolicy derivePolicy(const format::BundleManifest& manifest, const std::string& digest,
                            const std::vector<Identity>& identities);

}  // namespace canopy::security

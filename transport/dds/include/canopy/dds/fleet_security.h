#pragma once

/// A fleet participant's DDS Security from `--secure DIR` (docs/security.md): the host's or the
/// observer's files found and checked (canopy/security/startup_check.h), as the participant's
/// security settings. The one place that maps the keys directory's files to Fast DDS's.

#include <filesystem>
#include <string_view>

#include "canopy/dds/participant.h"

namespace canopy::dds {

/// `host`'s files (`robot_type` for a robot that joins as an open type, else empty), checked
/// now. Throws security::SecurityError with the refusal's reason.
ParticipantSecurity hostSecurity(const std::filesystem::path& secure_dir,
                                 const std::filesystem::path& bundle_dir, std::string_view host,
                                 std::string_view robot_type);

/// An observer's files (`canopy keys issue --observer NAME`: the simulator's telemetry reader,
/// the monitor), checked now. Throws security::SecurityError with the refusal's reason.
ParticipantSecurity observerSecurity(const std::filesystem::path& secure_dir,
                                     const std::filesystem::path& bundle_dir,
                                     std::string_view observer);

}  // namespace canopy::dds

#pragma once

// Issue options for the tests, without designated initializers (-Wmissing-field-initializers).

#include <chrono>
#include <string>

#include "canopy/security/keys.h"

/// Options for `name` (of open type `type` when given), valid from `from` for `until`.
inline canopy::security::IssueOptions options(std::string name, std::string type = {},
                                              std::chrono::seconds until = std::chrono::hours(24),
                                              std::chrono::seconds from = {}) {
  canopy::security::IssueOptions o;
  o.name = std::move(name);
  o.robot_type = std::move(type);
  o.valid_for = until;
  o.not_before_offset = from;
  return o;
}

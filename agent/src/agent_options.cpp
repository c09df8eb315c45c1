#include "canopy/agent/agent_options.h"

#include <fmt/format.h>

#include "canopy/format/duration.h"

namespace canopy::agent {

format::Duration parseOptionDuration(std::string_view option, std::string_view text) {
  format::DurationParse parsed = format::parseDuration(text, format::DurationSyntax::Option);
  if (!parsed) throw OptionError(fmt::format("{}: {}", option, parsed.error));
  return *parsed.value;
}

void addSetting(std::string_view assignment,
                std::map<std::string, std::string, std::less<>>& settings) {
  const auto eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    throw OptionError(fmt::format("--set `{}` is not KEY=VALUE", assignment));
  }
  settings[std::string(assignment.substr(0, eq))] = std::string(assignment.substr(eq + 1));
}

void validate(const AgentOptions& o) {
  if (o.bundle_dir.empty()) throw OptionError("no bundle directory given");
  const bool by_host = !o.host.empty();
  const bool by_type = !o.robot_type.empty() || !o.name.empty();
  if (by_host == by_type) {
    throw OptionError("give either --host NAME or --robot-type TYPE --name NAME");
  }
  if (by_type && (o.robot_type.empty() || o.name.empty())) {
    throw OptionError("--robot-type and --name go together");
  }
  if (o.transport != "udp" && o.transport != "shm") {
    throw OptionError(fmt::format("--transport `{}`: use udp or shm", o.transport));
  }
  if (o.domain > 232) throw OptionError(fmt::format("--domain {} is above 232", o.domain));
  if (!(o.speed > 0)) throw OptionError("--speed must be above 0");
  if (o.lease.count() <= 0) throw OptionError("--lease must be above 0");
  if (o.tick < format::Duration{0}) throw OptionError("--tick must not be negative");
}

}  // namespace canopy::agent

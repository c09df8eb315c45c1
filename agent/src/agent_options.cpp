#include "canopy/agent/agent_options.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <iterator>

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

namespace {

struct NetworkKey {
  std::string_view name;
  std::uint8_t dds::NetworkProfile::*field;
};
constexpr NetworkKey kNetworkKeys[] = {
    {"loss", &dds::NetworkProfile::loss},           {"data", &dds::NetworkProfile::data},
    {"data_frag", &dds::NetworkProfile::data_frag}, {"heartbeat", &dds::NetworkProfile::heartbeat},
    {"acknack", &dds::NetworkProfile::acknack},     {"gap", &dds::NetworkProfile::gap}};

std::string_view trimmed(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  return s.substr(first, s.find_last_not_of(" \t\r") - first + 1);
}

void readNetworkItem(std::string_view where, std::string_view item, dds::NetworkProfile& out) {
  const auto eq = item.find('=');
  if (eq == std::string_view::npos) {
    throw OptionError(fmt::format("{}: `{}` is not KEY=N%", where, item));
  }
  const std::string_view key = trimmed(item.substr(0, eq));
  std::string_view value = trimmed(item.substr(eq + 1));
  const auto* known = std::find_if(std::begin(kNetworkKeys), std::end(kNetworkKeys),
                                   [&](const NetworkKey& k) { return k.name == key; });
  if (known == std::end(kNetworkKeys)) {
    throw OptionError(fmt::format(
        "{}: unknown key `{}` (loss, data, data_frag, heartbeat, acknack, gap)", where, key));
  }
  if (value.ends_with('%')) value.remove_suffix(1);
  unsigned percent = 0;
  const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), percent);
  if (value.empty() || error != std::errc() || end != value.data() + value.size() ||
      percent > 100) {
    throw OptionError(
        fmt::format("{}: {}: `{}` is not a whole percent from 0 to 100", where, key, value));
  }
  out.*(known->field) = static_cast<std::uint8_t>(percent);
}

}  // namespace

dds::NetworkProfile loadNetworkProfile(std::string_view option, const std::string& spec_or_file) {
  std::string where(option);
  std::string text = spec_or_file;
  std::error_code ignored;
  if (std::filesystem::is_regular_file(spec_or_file, ignored)) {
    std::ifstream in(spec_or_file, std::ios::binary);
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    where = fmt::format("{} {}", option, spec_or_file);
  }
  dds::NetworkProfile profile;
  std::string_view rest = text;
  while (!rest.empty()) {
    const auto line_end = rest.find('\n');
    std::string_view line = rest.substr(0, line_end);
    rest = line_end == std::string_view::npos ? std::string_view() : rest.substr(line_end + 1);
    line = line.substr(0, line.find('#'));
    while (!line.empty()) {
      const auto comma = line.find(',');
      const std::string_view item = trimmed(line.substr(0, comma));
      line = comma == std::string_view::npos ? std::string_view() : line.substr(comma + 1);
      if (!item.empty()) readNetworkItem(where, item, profile);
    }
  }
  return profile;
}

std::string AgentOptions::logFor(std::string_view host) const {
  std::string path = log;
  for (auto at = path.find("{host}"); at != std::string::npos; at = path.find("{host}", at)) {
    path.replace(at, 6, host);
    at += host.size();
  }
  return path;
}

void addNameList(std::string_view option, std::string_view list, std::vector<std::string>& out) {
  while (true) {
    const auto comma = list.find(',');
    const std::string_view item = trimmed(list.substr(0, comma));
    if (item.empty()) throw OptionError(fmt::format("{}: an empty name in `{}`", option, list));
    out.emplace_back(item);
    if (comma == std::string_view::npos) return;
    list.remove_prefix(comma + 1);
  }
}

void validate(const AgentOptions& o) {
  if (o.bundle_dir.empty()) throw OptionError("no bundle directory given");
  const bool by_host = !o.hosts.empty();
  const bool by_type = !o.robot_type.empty() || !o.names.empty();
  if (by_host == by_type) {
    throw OptionError("give either --host NAME (or --hosts A,B) or --robot-type TYPE --name NAME");
  }
  if (by_type && (o.robot_type.empty() || o.names.empty())) {
    throw OptionError("--robot-type and --name go together");
  }
  const auto& names = o.hostNames();
  for (auto it = names.begin(); it != names.end(); ++it) {
    if (std::find(std::next(it), names.end(), *it) != names.end()) {
      throw OptionError(fmt::format("host `{}` is named twice", *it));
    }
  }
  if (names.size() > 1 && !o.log.empty() && o.log.find("{host}") == std::string::npos) {
    throw OptionError(fmt::format(
        "--log {}: with several hosts, name each host's log with {{host}} (e.g. {{host}}.trace)",
        o.log));
  }
  if (names.size() > 1 && o.view) throw OptionError("--view shows one host's tree: give one host");
  if (names.size() > 1 && !o.secure.empty()) {
    throw OptionError(
        "--secure runs one host per process: a participant has one certificate, and each "
        "host's permissions grant its own topics only");
  }
  if (o.transport != "udp" && o.transport != "shm") {
    throw OptionError(fmt::format("--transport `{}`: use udp or shm", o.transport));
  }
  if (o.network_bursts && !o.power_control) {
    throw OptionError("--network-bursts are set by `network loss=N%` lines: add --power-control");
  }
  if (o.start_on_stdin && o.epoch) {
    throw OptionError("--epoch gives the clock's origin, --start-on-stdin waits for it: give one");
  }
  if ((o.network.lossy() || o.network_bursts) && o.transport != "udp") {
    throw OptionError("--network-profile drops UDP messages: it needs --transport udp");
  }
  if (o.domain > 232) throw OptionError(fmt::format("--domain {} is above 232", o.domain));
  if (!(o.speed > 0)) throw OptionError("--speed must be above 0");
  if (o.lease.count() <= 0) throw OptionError("--lease must be above 0");
  if (o.tick < format::Duration{0}) throw OptionError("--tick must not be negative");
}

}  // namespace canopy::agent

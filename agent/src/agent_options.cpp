#include "canopy/agent/agent_options.h"

#include <fmt/format.h>

#include <charconv>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace canopy::agent {

format::Duration parseDuration(std::string_view text) {
  double value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  const std::string_view unit(end, static_cast<std::size_t>(text.data() + text.size() - end));
  const double scale = unit.empty() || unit == "s" ? 1e9
                       : unit == "ms"              ? 1e6
                       : unit == "us"              ? 1e3
                       : unit == "ns"              ? 1
                       : unit == "min"             ? 60e9
                                                   : -1;
  if (ec != std::errc() || value < 0 || scale < 0) {
    throw OptionError(fmt::format("`{}` is not a duration (try 50ms, 2s or 1.5)", text));
  }
  return format::Duration(static_cast<std::int64_t>(value * scale));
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

using Json = nlohmann::json;

std::string text(const Json& value, std::string_view key) {
  if (!value.is_string()) throw OptionError(fmt::format("`{}` must be a string", key));
  return value.get<std::string>();
}

std::string durationText(const Json& value, std::string_view key) {
  if (value.is_number()) return fmt::format("{}", value.get<double>());
  return text(value, key);
}

std::vector<std::string> texts(const Json& value, std::string_view key) {
  if (value.is_string()) return {value.get<std::string>()};
  if (!value.is_array()) throw OptionError(fmt::format("`{}` must be a string or an array", key));
  std::vector<std::string> out;
  for (const auto& item : value) out.push_back(text(item, key));
  return out;
}

bool flag(const Json& value, std::string_view key) {
  if (!value.is_boolean()) throw OptionError(fmt::format("`{}` must be true or false", key));
  return value.get<bool>();
}

void applyKey(const std::string& key, const Json& value, AgentOptions& o) {
  if (key == "host") {
    o.host = text(value, key);
  } else if (key == "robot-type") {
    o.robot_type = text(value, key);
  } else if (key == "name") {
    o.name = text(value, key);
  } else if (key == "domain") {
    if (!value.is_number_unsigned()) throw OptionError("`domain` must be a number from 0 to 232");
    o.domain = value.get<std::uint32_t>();
  } else if (key == "partition") {
    o.partition = text(value, key);
  } else if (key == "transport") {
    o.transport = text(value, key);
  } else if (key == "tick") {
    o.tick = parseDuration(durationText(value, key));
  } else if (key == "lease") {
    o.lease = std::chrono::duration_cast<std::chrono::milliseconds>(
        parseDuration(durationText(value, key)));
  } else if (key == "discovery-server") {
    o.discovery_server = text(value, key);
  } else if (key == "plugin") {
    o.plugins = texts(value, key);
  } else if (key == "set") {
    if (value.is_object()) {
      for (const auto& [k, v] : value.items())
        o.settings[k] = v.is_string() ? v.get<std::string>() : v.dump();
    } else {
      for (const auto& s : texts(value, key)) addSetting(s, o.settings);
    }
  } else if (key == "speed") {
    if (!value.is_number()) throw OptionError("`speed` must be a number");
    o.speed = value.get<double>();
  } else if (key == "epoch") {
    if (!value.is_number_integer()) throw OptionError("`epoch` must be an integer (ns)");
    o.epoch = value.get<std::int64_t>();
  } else if (key == "log") {
    o.log = text(value, key);
  } else if (key == "view") {
    o.view = flag(value, key);
  } else if (key == "quiet") {
    o.quiet = flag(value, key);
  } else {
    throw OptionError(fmt::format("unknown key `{}`", key));
  }
}

}  // namespace

void applyConfigFile(const std::string& path, AgentOptions& options,
                     const std::function<bool(std::string_view key)>& given) {
  std::ifstream in(path);
  if (!in) throw OptionError(fmt::format("{}: cannot read the config file", path));
  std::stringstream buffer;
  buffer << in.rdbuf();
  const Json config = Json::parse(buffer.str(), nullptr, false);
  if (config.is_discarded() || !config.is_object()) {
    throw OptionError(fmt::format("{}: not a JSON object", path));
  }
  for (const auto& [key, value] : config.items()) {
    if (given(key)) continue;
    try {
      applyKey(key, value, options);
    } catch (const OptionError& e) {
      throw OptionError(fmt::format("{}: {}", path, e.what()));
    }
  }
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

#include "json_config.h"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

namespace canopy::agent {
namespace {

using Json = nlohmann::json;

/// One value's text as CLI11 reads it from a command line.
std::string valueText(const std::string& key, const Json& value) {
  if (value.is_string()) return value.get<std::string>();
  if (value.is_boolean()) return value.get<bool>() ? "true" : "false";
  if (value.is_number()) return value.dump();
  throw CLI::ConfigError(
      fmt::format("`{}`: {} is not a string, a number or true/false", key, value.dump()));
}

}  // namespace

std::vector<CLI::ConfigItem> JsonConfig::from_config(std::istream& input) const {
  const Json config = Json::parse(input, nullptr, false);
  if (config.is_discarded() || !config.is_object()) {
    throw CLI::ConfigError("not a JSON object (docs/agents.md)");
  }
  std::vector<CLI::ConfigItem> items;
  for (const auto& [key, value] : config.items()) {
    CLI::ConfigItem item;
    item.name = key;
    if (value.is_array()) {
      for (const Json& element : value) item.inputs.push_back(valueText(key, element));
    } else if (value.is_object()) {
      for (const auto& [member, v] : value.items()) {
        item.inputs.push_back(member + "=" + (v.is_string() ? v.get<std::string>() : v.dump()));
      }
    } else {
      item.inputs.push_back(valueText(key, value));
    }
    items.push_back(std::move(item));
  }
  return items;
}

std::string JsonConfig::to_config(const CLI::App* app, bool default_also,
                                  bool /*write_description*/, std::string /*prefix*/) const {
  Json out = Json::object();
  for (const CLI::Option* option : app->get_options()) {
    if (!option->get_configurable() || option->get_lnames().empty()) continue;
    const std::string& name = option->get_lnames().front();
    std::vector<std::string> values = option->reduced_results();
    if (values.empty() && default_also && !option->get_default_str().empty()) {
      values = {option->get_default_str()};
    }
    if (values.empty()) continue;
    if (values.size() == 1 && option->get_expected_max() <= 1) {
      out[name] = values.front();
    } else {
      out[name] = values;
    }
  }
  return out.dump(2) + "\n";
}

}  // namespace canopy::agent

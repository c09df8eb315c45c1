#pragma once

/// The agent's config file format for CLI11: a JSON object whose keys are the long options
/// without their dashes (docs/agents.md). CLI11 reads TOML and INI itself; this reads JSON into
/// the same ConfigItems, so CLI11 converts and checks every value as it does a command-line one.

#include <CLI/CLI.hpp>
#include <istream>
#include <string>
#include <vector>

namespace canopy::agent {

class JsonConfig : public CLI::Config {
 public:
  /// `{"domain": 7, "plugin": ["a.so"], "set": {"sim.world": "w.yaml"}, "view": true}`: a
  /// string, number or bool is one value, an array one value per element, an object one
  /// `KEY=VALUE` per member (for `--set`). Throws CLI::ConfigError on anything else.
  std::vector<CLI::ConfigItem> from_config(std::istream& input) const override;
  /// The options `app` was given (and, with `default_also`, those it has defaults for) as such
  /// an object.
  std::string to_config(const CLI::App* app, bool default_also, bool write_description,
                        std::string prefix) const override;
};

}  // namespace canopy::agent

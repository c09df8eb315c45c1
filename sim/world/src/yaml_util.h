#pragma once

// Reading canopy's YAML files (world, scenario, map) with messages that name the file and the
// key: every accessor throws Error(file + ": " + key + ": " + problem).

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <initializer_list>
#include <string>
#include <string_view>

namespace canopy::sim::detail {

template <class Error>
class YamlReader {
 public:
  explicit YamlReader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(std::string_view key, std::string_view problem) const {
    if (key.empty()) throw Error(fmt::format("{}: {}", file_, problem));
    throw Error(fmt::format("{}: {}: {}", file_, key, problem));
  }

  YAML::Node loadFile() const {
    try {
      return YAML::LoadFile(file_);
    } catch (const YAML::BadFile&) {
      fail("", "cannot read the file");
    } catch (const YAML::ParserException& e) {
      fail("", fmt::format("invalid YAML at line {}: {}", e.mark.line + 1, e.msg));
    }
  }
  YAML::Node loadText(const std::string& text) const {
    try {
      return YAML::Load(text);
    } catch (const YAML::ParserException& e) {
      fail("", fmt::format("invalid YAML at line {}: {}", e.mark.line + 1, e.msg));
    }
  }

  void requireMap(const YAML::Node& node, std::string_view key) const {
    if (!node.IsMap()) fail(key, "must be a mapping");
  }
  /// Fails on a key of `node` not in `allowed`.
  void onlyKeys(const YAML::Node& node, std::string_view prefix,
                std::initializer_list<std::string_view> allowed) const {
    for (const auto& entry : node) {
      const std::string key = entry.first.as<std::string>();
      bool known = false;
      for (const auto a : allowed) known = known || a == key;
      if (!known) fail(join(prefix, key), "unknown key");
    }
  }

  double number(const YAML::Node& node, std::string_view key) const {
    if (!node.IsScalar()) fail(key, "must be a number");
    try {
      return node.as<double>();
    } catch (const YAML::Exception&) {
      fail(key, fmt::format("must be a number, not '{}'", node.Scalar()));
    }
  }
  double number(const YAML::Node& parent, std::string_view prefix, const char* key,
                double fallback) const {
    const YAML::Node n = parent[key];
    return n ? number(n, join(prefix, key)) : fallback;
  }
  std::string text(const YAML::Node& node, std::string_view key) const {
    if (!node.IsScalar()) fail(key, "must be a string");
    return node.Scalar();
  }
  bool boolean(const YAML::Node& node, std::string_view key) const {
    if (!node.IsScalar()) fail(key, "must be true/false or 0/1");
    const std::string& s = node.Scalar();
    if (s == "0" || s == "false") return false;
    if (s == "1" || s == "true") return true;
    fail(key, fmt::format("must be true/false or 0/1, not '{}'", s));
  }
  /// A list of exactly `n` numbers.
  Eigen::VectorXd numbers(const YAML::Node& node, std::string_view key, int n) const {
    if (!node.IsSequence() || static_cast<int>(node.size()) != n) {
      fail(key, fmt::format("must be a list of {} numbers", n));
    }
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v[i] = number(node[static_cast<std::size_t>(i)], key);
    return v;
  }

  static std::string join(std::string_view prefix, std::string_view key) {
    if (prefix.empty()) return std::string(key);
    return fmt::format("{}.{}", prefix, key);
  }
  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

}  // namespace canopy::sim::detail

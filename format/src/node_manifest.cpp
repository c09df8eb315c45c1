#include "canopy/format/node_manifest.h"

#include <fmt/format.h>

#include <array>
#include <nlohmann/json.hpp>
#include <optional>

namespace canopy::format {
namespace {

using Json = nlohmann::ordered_json;

constexpr std::array<std::string_view, 3> kDirections = {"input", "output", "inout"};
constexpr std::array<std::string_view, 2> kKinds = {"action", "condition"};
constexpr std::array<std::string_view, 3> kPlacements = {"any", "planner", "robot"};

template <std::size_t N>
std::string_view nameOf(const std::array<std::string_view, N>& names, auto value) {
  return names.at(static_cast<std::size_t>(value));
}

template <std::size_t N>
std::string choices(const std::array<std::string_view, N>& names) {
  std::string out;
  for (std::size_t i = 0; i < N; ++i) {
    out += (i == 0 ? "" : i + 1 == N ? " or " : ", ") + fmt::format("\"{}\"", names[i]);
  }
  return out;
}

Json poseJson(const Pose2D& p) {
  return {{"x", p.x}, {"y", p.y}, {"yaw", p.yaw}};
}

Json valueJson(const Value& value) {
  return std::visit(
      []<class T>(const T& v) -> Json {
        if constexpr (std::is_same_v<T, std::monostate>) {
          return nullptr;
        } else if constexpr (std::is_same_v<T, Duration>) {
          return v.count();
        } else if constexpr (std::is_same_v<T, Pose2D>) {
          return poseJson(v);
        } else if constexpr (std::is_same_v<T, std::vector<Duration>>) {
          Json out = Json::array();
          for (const Duration& d : v) out.push_back(d.count());
          return out;
        } else if constexpr (std::is_same_v<T, std::vector<Pose2D>>) {
          Json out = Json::array();
          for (const Pose2D& p : v) out.push_back(poseJson(p));
          return out;
        } else {
          return v;
        }
      },
      value.storage());
}

/// Where in the file a field is, for errors: `nodes[2] (MoveTo): ports[0] (goal)`.
class Reader {
 public:
  explicit Reader(std::string_view file) : file_(file) {}

  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw NodeManifestError(where.empty() ? fmt::format("{}: {}", file_, what)
                                          : fmt::format("{}: {}: {}", file_, where, what));
  }

  const Json& field(const Json& object, const char* key, const std::string& where) const {
    const auto it = object.find(key);
    if (it == object.end()) fail(where, fmt::format("\"{}\" is missing", key));
    return *it;
  }

  std::string text(const Json& object, const char* key, const std::string& where) const {
    const Json& v = field(object, key, where);
    if (!v.is_string()) fail(where, fmt::format("\"{}\" must be a string, not {}", key, v.dump()));
    return v.get<std::string>();
  }

  std::int64_t integer(const Json& object, const char* key, const std::string& where) const {
    const Json& v = field(object, key, where);
    if (!v.is_number_integer() || (v.is_number_unsigned() && v.get<std::uint64_t>() > INT64_MAX)) {
      fail(where, fmt::format("\"{}\" must be an integer, not {}", key, v.dump()));
    }
    return v.get<std::int64_t>();
  }

  bool flag(const Json& object, const char* key, const std::string& where) const {
    const Json& v = field(object, key, where);
    if (!v.is_boolean())
      fail(where, fmt::format("\"{}\" must be true or false, not {}", key, v.dump()));
    return v.get<bool>();
  }

  const Json& array(const Json& object, const char* key, const std::string& where) const {
    const Json& v = field(object, key, where);
    if (!v.is_array()) fail(where, fmt::format("\"{}\" must be an array", key));
    return v;
  }

  template <class E, std::size_t N>
  E oneOf(const Json& object, const char* key, const std::array<std::string_view, N>& names,
          const std::string& where) const {
    const std::string value = text(object, key, where);
    for (std::size_t i = 0; i < N; ++i) {
      if (names[i] == value) return static_cast<E>(i);
    }
    fail(where, fmt::format("\"{}\": \"{}\" is not {}", key, value, choices(names)));
  }

  Value value(const Json& v, ValueType type, const std::string& where) const {
    if (type.is_array) {
      if (!v.is_array()) fail(where, fmt::format("\"default\" must be an array, not {}", v.dump()));
      const ValueType element{type.base, false};
      switch (type.base) {
        case BaseType::Bool:
          return list<bool>(v, element, where);
        case BaseType::Int:
          return list<std::int64_t>(v, element, where);
        case BaseType::Float:
          return list<double>(v, element, where);
        case BaseType::String:
          return list<std::string>(v, element, where);
        case BaseType::Duration:
          return list<Duration>(v, element, where);
        case BaseType::Pose2D:
          return list<Pose2D>(v, element, where);
        case BaseType::Opaque:
          break;
      }
      fail(where, "an opaque port has no default");
    }
    const auto wrong = [&] {
      fail(where, fmt::format("\"default\": {} is not of type {}", v.dump(), typeName(type)));
    };
    switch (type.base) {
      case BaseType::Bool:
        if (!v.is_boolean()) wrong();
        return Value(v.get<bool>());
      case BaseType::Int:
        if (!v.is_number_integer() || v.is_number_unsigned()) {
          if (!v.is_number_unsigned() || v.get<std::uint64_t>() > INT64_MAX) wrong();
        }
        return Value(v.get<std::int64_t>());
      case BaseType::Float:
        if (!v.is_number()) wrong();
        return Value(v.get<double>());
      case BaseType::String:
        if (!v.is_string()) wrong();
        return Value(v.get<std::string>());
      case BaseType::Duration:
        if (!v.is_number_integer()) wrong();
        return Value(Duration{v.get<std::int64_t>()});
      case BaseType::Pose2D: {
        if (!v.is_object()) wrong();
        Pose2D p;
        for (auto [key, slot] :
             {std::pair{"x", &p.x}, std::pair{"y", &p.y}, std::pair{"yaw", &p.yaw}}) {
          const auto it = v.find(key);
          if (it == v.end() || !it->is_number()) wrong();
          *slot = it->get<double>();
        }
        return Value(p);
      }
      case BaseType::Opaque:
        fail(where, "an opaque port has no default");
    }
    wrong();
    return {};
  }

  template <class T>
  Value list(const Json& v, ValueType element, const std::string& where) const {
    std::vector<T> out;
    for (const Json& e : v) out.push_back(*value(e, element, where).get<T>());
    return Value(std::move(out));
  }

  ManifestPort port(const Json& p, const std::string& where) const {
    if (!p.is_object()) fail(where, "must be an object");
    ManifestPort out;
    out.name = text(p, "name", where);
    const std::string at = fmt::format("{} ({})", where, out.name);
    out.direction = oneOf<ManifestPort::Direction>(p, "direction", kDirections, at);
    const std::string type = text(p, "type", at);
    const std::optional<ValueType> parsed = typeFromName(type);
    if (!parsed) {
      fail(at, fmt::format("\"type\": \"{}\" is not a type (bool, int, float, string, duration, "
                           "pose or opaque; [] for arrays)",
                           type));
    }
    out.type = *parsed;
    if (out.type.base == BaseType::Opaque) out.opaque_type = text(p, "opaque_type", at);
    out.description = text(p, "description", at);
    if (const auto d = p.find("default"); d != p.end()) out.default_value = value(*d, out.type, at);
    return out;
  }

  ManifestNode node(const Json& n, const std::string& where) const {
    if (!n.is_object()) fail(where, "must be an object");
    ManifestNode out;
    out.name = text(n, "name", where);
    const std::string at = fmt::format("{} ({})", where, out.name);
    out.kind = oneOf<ManifestNode::Kind>(n, "kind", kKinds, at);
    out.stateful = flag(n, "stateful", at);
    out.placement = oneOf<ManifestNode::Placement>(n, "placement", kPlacements, at);
    out.description = text(n, "description", at);
    out.source = text(n, "source", at);
    const Json& ports = array(n, "ports", at);
    for (std::size_t i = 0; i < ports.size(); ++i) {
      out.ports.push_back(port(ports[i], fmt::format("{}: ports[{}]", at, i)));
    }
    return out;
  }

  ManifestBuiltin builtin(const Json& b, const std::string& where) const {
    if (!b.is_object()) fail(where, "must be an object");
    ManifestBuiltin out;
    out.name = text(b, "name", where);
    const std::string at = fmt::format("{} ({})", where, out.name);
    out.category = text(b, "category", at);
    out.min_children = integer(b, "min_children", at);
    out.max_children = integer(b, "max_children", at);
    out.description = text(b, "description", at);
    const Json& params = array(b, "params", at);
    for (std::size_t i = 0; i < params.size(); ++i) {
      const std::string pat = fmt::format("{}: params[{}]", at, i);
      if (!params[i].is_object()) fail(pat, "must be an object");
      out.params.push_back({text(params[i], "name", pat), text(params[i], "type", pat),
                            integer(params[i], "default", pat),
                            text(params[i], "description", pat)});
    }
    return out;
  }

 private:
  std::string_view file_;
};

}  // namespace

std::string writeNodeManifest(const NodeManifest& manifest) {
  Json out;
  out["canopy_manifest"] = 1;
  Json nodes = Json::array();
  for (const ManifestNode& n : manifest.nodes) {
    Json node;
    node["name"] = n.name;
    node["kind"] = nameOf(kKinds, n.kind);
    node["stateful"] = n.stateful;
    node["placement"] = nameOf(kPlacements, n.placement);
    node["description"] = n.description;
    node["source"] = n.source;
    Json ports = Json::array();
    for (const ManifestPort& p : n.ports) {
      Json port;
      port["name"] = p.name;
      port["direction"] = nameOf(kDirections, p.direction);
      port["type"] = typeName(p.type);
      if (!p.opaque_type.empty()) port["opaque_type"] = p.opaque_type;
      port["description"] = p.description;
      if (!p.default_value.empty()) port["default"] = valueJson(p.default_value);
      ports.push_back(std::move(port));
    }
    node["ports"] = std::move(ports);
    nodes.push_back(std::move(node));
  }
  out["nodes"] = std::move(nodes);
  Json builtins = Json::array();
  for (const ManifestBuiltin& b : manifest.builtins) {
    Json builtin;
    builtin["name"] = b.name;
    builtin["category"] = b.category;
    builtin["min_children"] = b.min_children;
    builtin["max_children"] = b.max_children;
    builtin["description"] = b.description;
    Json params = Json::array();
    for (const ManifestBuiltinParam& p : b.params) {
      params.push_back({{"name", p.name},
                        {"type", p.type},
                        {"default", p.default_value},
                        {"description", p.description}});
    }
    builtin["params"] = std::move(params);
    builtins.push_back(std::move(builtin));
  }
  out["builtins"] = std::move(builtins);
  return out.dump(2) + "\n";
}

NodeManifest readNodeManifest(std::string_view text, std::string_view file) {
  const Reader r(file);
  const Json j = Json::parse(text.begin(), text.end(), nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    r.fail("", "not a JSON object (write a node manifest with `canopy nodes`)");
  }
  const auto version = j.find("canopy_manifest");
  if (version == j.end() || *version != 1) {
    r.fail("",
           "not a canopy node manifest of version 1 (\"canopy_manifest\": 1; write one with "
           "`canopy nodes`)");
  }
  NodeManifest out;
  const Json& nodes = r.array(j, "nodes", "");
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    out.nodes.push_back(r.node(nodes[i], fmt::format("nodes[{}]", i)));
  }
  if (const auto b = j.find("builtins"); b != j.end()) {
    if (!b->is_array()) r.fail("", "\"builtins\" must be an array");
    for (std::size_t i = 0; i < b->size(); ++i) {
      out.builtins.push_back(r.builtin((*b)[i], fmt::format("builtins[{}]", i)));
    }
  }
  return out;
}

}  // namespace canopy::format

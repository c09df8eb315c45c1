#include "canopy/engine/registry.h"

#include <dlfcn.h>
#include <fmt/format.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace canopy::engine {

namespace {

/// Where CANOPY_REGISTER_NODE's initialisers put nodes: the global registry, or the registry
/// whose loadPlugin() is running dlopen.
NodeRegistry* g_load_target = nullptr;
std::string g_load_source;

/// What each plugin registered when it was first opened: a second registry loading the same
/// path gets copies, since dlopen does not run a loaded object's initialisers again.
std::map<std::string, std::vector<NodeTypeInfo>>& pluginCatalogue() {
  static std::map<std::string, std::vector<NodeTypeInfo>> catalogue;
  return catalogue;
}

nlohmann::json toJson(const Value& value) {
  return std::visit(
      []<class T>(const T& v) -> nlohmann::json {
        if constexpr (std::is_same_v<T, std::monostate>) {
          return nullptr;
        } else if constexpr (std::is_same_v<T, Duration>) {
          return v.count();
        } else if constexpr (std::is_same_v<T, Pose2D>) {
          return {{"x", v.x}, {"y", v.y}, {"yaw", v.yaw}};
        } else if constexpr (std::is_same_v<T, std::vector<Duration>>) {
          nlohmann::json out = nlohmann::json::array();
          for (const Duration& d : v) out.push_back(d.count());
          return out;
        } else if constexpr (std::is_same_v<T, std::vector<Pose2D>>) {
          nlohmann::json out = nlohmann::json::array();
          for (const Pose2D& p : v) out.push_back({{"x", p.x}, {"y", p.y}, {"yaw", p.yaw}});
          return out;
        } else {
          return v;
        }
      },
      value.storage());
}

std::string_view directionName(PortDirection d) {
  switch (d) {
    case PortDirection::Input:
      return "input";
    case PortDirection::Output:
      return "output";
    case PortDirection::InOut:
      return "inout";
  }
  return "input";
}

std::string_view placementName(Placement p) {
  switch (p) {
    case Placement::Any:
      return "any";
    case Placement::Planner:
      return "planner";
    case Placement::Robot:
      return "robot";
  }
  return "any";
}

std::string_view categoryName(KindCategory c) {
  switch (c) {
    case KindCategory::Control:
      return "control";
    case KindCategory::Decorator:
      return "decorator";
    case KindCategory::Leaf:
      return "leaf";
  }
  return "leaf";
}

}  // namespace

NodeRegistry& NodeRegistry::global() {
  static NodeRegistry registry;
  return registry;
}

void NodeRegistry::add(NodeTypeInfo info) {
  if (info.name.empty()) throw std::invalid_argument("a node type needs a name");
  if (types_.contains(info.name)) {
    throw std::invalid_argument(fmt::format("node type '{}' is registered twice", info.name));
  }
  std::string name = info.name;
  types_.emplace(std::move(name), std::move(info));
}

void NodeRegistry::addAll(const NodeRegistry& other) {
  for (const auto& [name, info] : other.types_) add(info);
}

const NodeTypeInfo* NodeRegistry::find(std::string_view name) const {
  const auto it = types_.find(name);
  return it == types_.end() ? nullptr : &it->second;
}

std::vector<const NodeTypeInfo*> NodeRegistry::types() const {
  std::vector<const NodeTypeInfo*> out;
  out.reserve(types_.size());
  for (const auto& [name, info] : types_) out.push_back(&info);
  return out;
}

void NodeRegistry::loadPlugin(const std::string& path) {
  if (plugins_.contains(path)) return;
  if (const auto known = pluginCatalogue().find(path); known != pluginCatalogue().end()) {
    std::vector<std::string> names;
    for (const NodeTypeInfo& info : known->second) {
      add(info);
      names.push_back(info.name);
    }
    plugins_[path] = std::move(names);
    return;
  }
  pluginCatalogue()[path];
  g_load_target = this;
  g_load_source = path;
  // The handle is never closed: node objects and their vtables live in the plugin.
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  g_load_target = nullptr;
  g_load_source.clear();
  if (!handle) {
    pluginCatalogue().erase(path);
    throw std::runtime_error(fmt::format("cannot load plugin: {}", dlerror()));
  }
  std::vector<std::string> names;
  for (const auto& [name, info] : types_) {
    if (info.source == path) names.push_back(name);
  }
  plugins_[path] = std::move(names);
}

std::string NodeRegistry::manifestJson() const {
  nlohmann::ordered_json manifest;
  manifest["canopy_manifest"] = 1;
  nlohmann::ordered_json nodes = nlohmann::ordered_json::array();
  for (const auto& [name, info] : types_) {
    nlohmann::ordered_json node;
    node["name"] = info.name;
    node["kind"] = info.role == NodeRole::Condition ? "condition" : "action";
    node["stateful"] = info.stateful;
    node["placement"] = placementName(info.placement);
    node["description"] = info.description;
    node["source"] = info.source;
    nlohmann::ordered_json ports = nlohmann::ordered_json::array();
    for (const PortInfo& p : info.ports) {
      nlohmann::ordered_json port;
      port["name"] = p.name;
      port["direction"] = directionName(p.direction);
      port["type"] = typeName(p.type);
      if (!p.opaque_type.empty()) port["opaque_type"] = p.opaque_type;
      port["description"] = p.description;
      if (!p.default_value.empty()) port["default"] = toJson(p.default_value);
      ports.push_back(std::move(port));
    }
    node["ports"] = std::move(ports);
    nodes.push_back(std::move(node));
  }
  manifest["nodes"] = std::move(nodes);
  nlohmann::ordered_json builtins = nlohmann::ordered_json::array();
  for (const KindInfo& k : allKinds()) {
    if (k.kind == NodeKind::UserNode) continue;
    nlohmann::ordered_json b;
    b["name"] = k.name;
    b["category"] = categoryName(k.category);
    b["min_children"] = k.min_children;
    b["max_children"] = k.max_children;
    b["description"] = k.description;
    nlohmann::ordered_json params = nlohmann::ordered_json::array();
    for (const KindParam& p : k.params) {
      params.push_back({{"name", p.key},
                        {"type", p.field == ParamField::Duration ? "duration"
                                 : p.field == ParamField::Flag   ? "bool"
                                                                 : "int"},
                        {"default", p.default_value},
                        {"description", p.description}});
    }
    b["params"] = std::move(params);
    builtins.push_back(std::move(b));
  }
  manifest["builtins"] = std::move(builtins);
  return manifest.dump(2) + "\n";
}

void NodeRegistry::writeManifest(const std::string& path) const {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw std::runtime_error(fmt::format("cannot write manifest '{}'", path));
  out << manifestJson();
  if (!out) throw std::runtime_error(fmt::format("cannot write manifest '{}'", path));
}

bool detail::registerAtLoad(NodeTypeInfo info) {
  NodeRegistry& target = g_load_target ? *g_load_target : NodeRegistry::global();
  if (g_load_target) {
    info.source = g_load_source;
    pluginCatalogue()[g_load_source].push_back(info);
  }
  target.add(std::move(info));
  return true;
}

}  // namespace canopy::engine

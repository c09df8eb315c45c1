#include "canopy/engine/registry.h"

#include <dlfcn.h>
#include <fmt/format.h>

#include <fstream>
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

format::ManifestPort::Direction manifestDirection(PortDirection d) {
  switch (d) {
    case PortDirection::Input:
      return format::ManifestPort::Direction::Input;
    case PortDirection::Output:
      return format::ManifestPort::Direction::Output;
    case PortDirection::InOut:
      return format::ManifestPort::Direction::InOut;
  }
  return format::ManifestPort::Direction::Input;
}

format::ManifestNode::Placement manifestPlacement(Placement p) {
  switch (p) {
    case Placement::Any:
      return format::ManifestNode::Placement::Any;
    case Placement::Planner:
      return format::ManifestNode::Placement::Planner;
    case Placement::Robot:
      return format::ManifestNode::Placement::Robot;
  }
  return format::ManifestNode::Placement::Any;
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

std::string_view paramTypeName(ParamField field) {
  switch (field) {
    case ParamField::Duration:
      return "duration";
    case ParamField::Flag:
      return "bool";
    case ParamField::Count:
    case ParamField::Count2:
      return "int";
  }
  return "int";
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

format::NodeManifest NodeRegistry::manifest() const {
  format::NodeManifest manifest;
  for (const auto& [name, info] : types_) {
    format::ManifestNode node;
    node.name = info.name;
    node.kind = info.role == NodeRole::Condition ? format::ManifestNode::Kind::Condition
                                                 : format::ManifestNode::Kind::Action;
    node.stateful = info.stateful;
    node.placement = manifestPlacement(info.placement);
    node.description = info.description;
    node.source = info.source;
    for (const PortInfo& p : info.ports) {
      node.ports.push_back({p.name, manifestDirection(p.direction), p.type, p.opaque_type,
                            p.description, p.default_value});
    }
    manifest.nodes.push_back(std::move(node));
  }
  for (const KindInfo& k : allKinds()) {
    if (k.kind == NodeKind::UserNode) continue;
    format::ManifestBuiltin builtin{std::string(k.name),
                                    std::string(categoryName(k.category)),
                                    k.min_children,
                                    k.max_children,
                                    std::string(k.description),
                                    {}};
    for (const KindParam& p : k.params) {
      builtin.params.push_back({std::string(p.key), std::string(paramTypeName(p.field)),
                                p.default_value, std::string(p.description)});
    }
    manifest.builtins.push_back(std::move(builtin));
  }
  return manifest;
}

std::string NodeRegistry::manifestJson() const {
  return format::writeNodeManifest(manifest());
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

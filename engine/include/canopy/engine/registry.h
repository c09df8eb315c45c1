#pragma once

/// The catalogue of user node types, and the node manifest the compiler checks against.
///
/// Register a node type (see user_node.h for the contract) once, at namespace scope, in the
/// program or in a plugin shared object:
///
///   CANOPY_REGISTER_NODE(MoveTo, "MoveTo", Robot)       // placement: Any, Planner or Robot
///
/// In the program, the node lands in NodeRegistry::global(). In a plugin, built as a shared
/// library linking canopy::engine, it lands in the registry whose loadPlugin() opened it.
///
/// The registry's types are the node manifest the compiler reads (`manifest()`, written by
/// `canopy nodes`); its data type and JSON schema are format/node_manifest.h.

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "canopy/engine/user_node.h"
#include "canopy/format/node_manifest.h"

namespace canopy::engine {

enum class NodeRole : std::uint8_t { Action, Condition };
enum class Placement : std::uint8_t { Any, Planner, Robot };

using NodeFactory = std::function<std::unique_ptr<UserNode>(const NodeContext&)>;

struct NodeTypeInfo {
  std::string name;
  NodeRole role = NodeRole::Action;
  bool stateful = false;
  Placement placement = Placement::Any;
  std::string description;
  PortList ports;
  NodeFactory factory;
  std::string source = "program";
};

class NodeRegistry {
 public:
  NodeRegistry() = default;
  NodeRegistry(const NodeRegistry&) = delete;
  NodeRegistry& operator=(const NodeRegistry&) = delete;

  /// The registry CANOPY_REGISTER_NODE fills in the program.
  static NodeRegistry& global();

  /// Adds a type; throws std::invalid_argument if the name is taken.
  void add(NodeTypeInfo info);

  template <class T>
  void add(std::string name, Placement placement) {
    add(describe<T>(std::move(name), placement));
  }

  /// Copies every type of `other` (e.g. the global registry into a test's own).
  void addAll(const NodeRegistry& other);

  const NodeTypeInfo* find(std::string_view name) const;
  std::vector<const NodeTypeInfo*> types() const;  ///< Sorted by name.

  /// Opens a plugin with dlopen; the nodes it registers land here. Loading the same path twice
  /// into one registry is a no-op; another registry loading it gets the same types. Not
  /// thread-safe. Throws std::runtime_error with dlerror()'s text.
  void loadPlugin(const std::string& path);

  /// Every registered type (sorted by name) and the engine's built-in kinds.
  format::NodeManifest manifest() const;
  /// manifest() as JSON (format::writeNodeManifest).
  std::string manifestJson() const;
  void writeManifest(const std::string& path) const;

  template <class T>
  static NodeTypeInfo describe(std::string name, Placement placement) {
    static_assert(std::is_base_of_v<UserNode, T>, "user nodes derive from a canopy node base");
    NodeTypeInfo info;
    info.name = std::move(name);
    info.role = std::is_base_of_v<ConditionNode, T> ? NodeRole::Condition : NodeRole::Action;
    info.stateful = std::is_base_of_v<StatefulActionNode, T>;
    info.placement = placement;
    if constexpr (requires { T::kDescription; }) info.description = std::string(T::kDescription);
    info.ports = T::providedPorts();
    info.factory = [](const NodeContext& ctx) -> std::unique_ptr<UserNode> {
      return std::make_unique<T>(ctx);
    };
    return info;
  }

 private:
  std::map<std::string, NodeTypeInfo, std::less<>> types_;
  std::map<std::string, std::vector<std::string>> plugins_;  ///< path -> type names.
};

namespace detail {
/// Called by CANOPY_REGISTER_NODE's static initialiser.
bool registerAtLoad(NodeTypeInfo info);
}  // namespace detail

}  // namespace canopy::engine

#define CANOPY_DETAIL_CAT2(a, b) a##b
#define CANOPY_DETAIL_CAT(a, b) CANOPY_DETAIL_CAT2(a, b)
#define CANOPY_REGISTER_NODE(TYPE, NAME, PLACEMENT)                                            \
  static const bool CANOPY_DETAIL_CAT(canopy_registered_node_, __COUNTER__) =                  \
      ::canopy::engine::detail::registerAtLoad(::canopy::engine::NodeRegistry::describe<TYPE>( \
          NAME, ::canopy::engine::Placement::PLACEMENT))

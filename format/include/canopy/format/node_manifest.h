#pragma once

/// The node manifest (`nodes.json`): the user C++ node types a program may call, written by the
/// engine's registry (`canopy nodes PLUGIN -o nodes.json`, engine/registry.h) and read by the
/// compiler (`canopy check --nodes nodes.json`), which type-checks calls against it. One data
/// type and one JSON schema, version 1:
///
///   {
///     "canopy_manifest": 1,
///     "nodes": [                                  // user node types, sorted by name
///       { "name": "MoveTo",
///         "kind": "action" | "condition",
///         "stateful": true,                       // false: finishes within one tick
///         "placement": "any" | "planner" | "robot",
///         "description": "Drive to a pose.",
///         "source": "program" | "<plugin path>",
///         "ports": [                              // in declaration order
///           { "name": "goal",
///             "direction": "input" | "output" | "inout",
///             "type": "pose",                     // tree-format type name, "int[]" for arrays,
///                                                 // "opaque" with "opaque_type": "Path"
///             "description": "target pose",
///             "default": <JSON value>  } ] } ],   // only when the port has a default; pose as
///                                                 // {"x":..,"y":..,"yaw":..}, duration as ns
///     "builtins": [                               // the engine's own kinds, for reference
///       { "name": "Parallel", "category": "control" | "decorator" | "leaf",
///         "min_children": 2, "max_children": -1,
///         "params": [ { "name": "success", "type": "int" | "bool" | "duration",
///                       "default": -1, "description": "..." } ] } ]
///   }
///
/// A reader may omit `builtins` (the compiler does not need them); every other field is
/// required, except `opaque_type` (opaque ports only) and `default`.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "canopy/format/value.h"

namespace canopy::format {

struct ManifestPort {
  enum class Direction : std::uint8_t { Input, Output, InOut };
  std::string name;
  Direction direction = Direction::Input;
  ValueType type;
  std::string opaque_type;  ///< For opaque ports: the user type's name.
  std::string description;
  Value default_value;  ///< Empty: the port must be bound.
  friend bool operator==(const ManifestPort&, const ManifestPort&) = default;
};

struct ManifestNode {
  enum class Kind : std::uint8_t { Action, Condition };
  enum class Placement : std::uint8_t { Any, Planner, Robot };
  std::string name;
  Kind kind = Kind::Action;
  bool stateful = false;
  Placement placement = Placement::Any;
  std::string description;
  std::string source;  ///< "program" or the plugin's path.
  std::vector<ManifestPort> ports;
  friend bool operator==(const ManifestNode&, const ManifestNode&) = default;
};

struct ManifestBuiltinParam {
  std::string name;
  std::string type;  ///< "int", "bool" or "duration".
  std::int64_t default_value = 0;
  std::string description;
  friend bool operator==(const ManifestBuiltinParam&, const ManifestBuiltinParam&) = default;
};

struct ManifestBuiltin {
  std::string name;
  std::string category;  ///< "control", "decorator" or "leaf".
  std::int64_t min_children = 0;
  std::int64_t max_children = 0;  ///< -1: any number.
  std::string description;
  std::vector<ManifestBuiltinParam> params;
  friend bool operator==(const ManifestBuiltin&, const ManifestBuiltin&) = default;
};

struct NodeManifest {
  std::vector<ManifestNode> nodes;
  std::vector<ManifestBuiltin> builtins;
  friend bool operator==(const NodeManifest&, const NodeManifest&) = default;
};

/// A manifest that is not one: the message names the file and the field, e.g.
/// `nodes.json: nodes[2] (MoveTo): ports[0] (goal): "type": "flaot" is not a type (...)`.
struct NodeManifestError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The manifest as JSON text, two-space indented, with a final newline.
std::string writeNodeManifest(const NodeManifest& manifest);
/// Reads and checks `text`; `file` names it in errors. Throws NodeManifestError.
NodeManifest readNodeManifest(std::string_view text, std::string_view file);

}  // namespace canopy::format

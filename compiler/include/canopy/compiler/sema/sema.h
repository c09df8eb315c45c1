#pragma once
/// Semantic analysis: resolves every name, checks types, arities, port
/// directions and where each node may run, and reports lint warnings.
///
/// Before: modules parsed without syntax errors, imports loaded.
/// After:  every NameExpr and CallExpr has its `symbol`/`target`/`robot`, every
///         Expr its `type`, every Arg its `port`; `Program` describes the fleet.

#include <deque>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "canopy/compiler/syntax/ast.h"
#include "canopy/compiler/syntax/diagnostics.h"

namespace canopy {

enum class SymbolKind : std::uint8_t {
  Const,
  GlobalVar,  ///< a planner blackboard variable
  LocalVar,   ///< a tree-local blackboard variable
  Param,      ///< a tree parameter
  LoopRobot,  ///< the variable of `for each r: Turtle`
  Action,
  Condition,
  Tree,
  Planner,
  Robot,
  RobotType,
  OpaqueType,
  Builtin,  ///< a value function: Pose2D, len, abs, min, max
};
const char* describe(SymbolKind kind);

struct Symbol {
  SymbolKind kind;
  std::string name;
  SourceRange range;  ///< where it is defined
  FileId module = kNoFile;
  Type type;  ///< value type (variables, params, robots), result type (builtins)

  const ast::Decl* decl = nullptr;    ///< Const, GlobalVar, Action, Condition, Tree, OpaqueType
  const ast::VarDecl* var = nullptr;  ///< Const, GlobalVar, LocalVar
  const ast::Port* port = nullptr;    ///< Param
  const ast::FleetMember* member = nullptr;  ///< Planner, Robot, RobotType
  const ast::TreeDecl* owner = nullptr;      ///< LocalVar, Param, LoopRobot
  std::string robot_type;                    ///< Robot: its type
  std::uint32_t reads = 0;                   ///< filled while checking, for W0001/W0003
};

/// Settings of a host or robot type, after checking.
struct HostSettings {
  std::int64_t tick_nanoseconds = 0;  ///< 0: the runtime's default
};
struct RobotTypeInfo {
  const Symbol* symbol = nullptr;
  HostSettings settings;
  const Symbol* recovery = nullptr;  ///< the tree under Fallback(task_server, recovery)
  bool open = false;                 ///< robots of this type may join at run time
};

/// The checked program: the fleet and the symbol table.
struct Program {
  std::deque<Symbol> symbols;  ///< stable addresses
  std::map<std::string, const Symbol*> globals;
  const Symbol* planner = nullptr;
  HostSettings planner_settings;
  const ast::TreeDecl* main_tree = nullptr;
  std::vector<const Symbol*> robots;  ///< named robots in declaration order
  std::map<std::string, RobotTypeInfo> robot_types;
  /// Settings given on named robots (`robot r1: T { tick = 30ms; }`); they override the type's.
  std::map<std::string, HostSettings> robot_settings;
  bool has_fleet = false;
};

/// Runs semantic analysis over `modules` (the root module last).
std::unique_ptr<Program> analyze(const std::vector<ast::Module*>& modules, FileId root,
                                 DiagnosticEngine& diags);

}  // namespace canopy

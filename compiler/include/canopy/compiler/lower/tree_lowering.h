#pragma once
/// TreeLowering: one host tree of the split program -> the runtime's TreeSpec for that host.
///
/// Before: the SplitProgram is complete (SplitPass ran, no errors); its expressions are checked.
/// After:  a TreeSpec that validateTree accepts, for hosts[host]. Node kinds map one to one
///         (docs/bundle-format.md lists the table). Subtree instances are inlined as a node
///         named `Tree#k`: a Sequence of the body, or, when the instance has locals with
///         initialisers or copied parameters, `IfThenElse(Script enter, body)`, which sets them
///         on every entry and returns the body's status (SKIPPED too); locals are slots
///         `Tree#k.name`. A call or a client whose arguments are computed is likewise
///         `IfThenElse(Script arguments|command, call)`. Output and array parameters bound
///         to a variable alias its slot; constants are folded. Channel fields are slots
///         `a<i>.<field>` unless the value is already a slot of the right type.
///         `for each` becomes a ForEach node (type = the robot type) whose body uses only its
///         own instances' variables: each robot's instance has a blackboard of its own.
///         Every node records where it comes from (TreeSpec::origins): the position of the
///         statement it was lowered from, a synthesised node (an argument script, a server's
///         wrapper) that of the statement it serves; files are named by `source_name`.
/// Throws LoweringError for what the runtime cannot run (arrays of arrays, a `for each` body
/// sharing variables with the enclosing tree...).

#include <functional>
#include <map>
#include <set>
#include <string>

#include "canopy/compiler/lower/expression_lowering.h"
#include "canopy/compiler/split/split_ir.h"
#include "canopy/format/tree_spec.h"

namespace canopy::lower {

class TreeLowering final : NameResolver {
 public:
  /// How a source file is named in the tree (as the bundle manifest names it).
  using SourceName = std::function<std::string(FileId)>;
  TreeLowering(const split::SplitProgram& program, split::HostId host, SourceName source_name);
  format::TreeSpec run();

  NameBinding resolve(const ast::NameExpr& name, std::uint32_t instance) override;
  std::int32_t slotOf(const ast::NameExpr& name, std::uint32_t instance) override;

 private:
  using VarKey = std::pair<std::uint32_t, const Symbol*>;
  using ParamKey = std::pair<std::uint32_t, std::string>;
  struct ParamValue {
    const ast::Expr* expr = nullptr;  ///< a constant, folded in `instance`
    std::uint32_t instance = 0;
  };

  void lower(const split::Node& n, std::set<std::string>& siblings);
  std::uint32_t open(format::NodeKind kind, std::string base, std::set<std::string>& siblings,
                     const std::string& doc);
  void close(std::uint32_t node) {
    spec_.nodes[node].end = static_cast<std::uint32_t>(spec_.nodes.size());
  }
  void lowerChildren(const split::Node& n);
  void lowerComposite(const split::Node& n, std::set<std::string>& siblings);
  void lowerDecorator(const split::Node& n, std::set<std::string>& siblings);
  void lowerCall(const split::Node& n, std::set<std::string>& siblings);
  void lowerSubtree(const split::Node& n, std::set<std::string>& siblings);
  /// The statements of a tree instance's body (an AlwaysSuccess when it has none).
  void lowerBody(const split::Node& n, std::set<std::string>& siblings);
  /// Opens `IfThenElse(Script binding, ...)` under the name `base`: the caller lowers the one
  /// node whose arguments `binding` computes into `inner`, then closes the returned node.
  std::uint32_t openBinding(std::string base, const char* script, format::Expression binding,
                            std::set<std::string>& siblings, std::set<std::string>& inner,
                            const std::string& doc);
  void lowerClient(const split::Node& n, std::set<std::string>& siblings);
  void lowerServer(const split::Node& n, std::set<std::string>& siblings);
  void lowerServerSet(const split::Node& n, const split::Node* recovery,
                      std::set<std::string>& siblings);
  void leafScript(format::NodeKind kind, std::string base, format::Expression e,
                  std::set<std::string>& siblings, const std::string& doc);

  std::int32_t addSlot(const std::string& name, const Type& type, SourceRange at,
                       format::Value initial = {});
  /// The slot a value of `type` read by `e` can be bound to directly, or -1.
  std::int32_t directSlot(const ast::Expr& e, const Type& type, std::uint32_t instance);
  std::int64_t countArg(const split::Node& n, const char* port, std::int64_t fallback);
  format::Duration durationArg(const split::Node& n, const char* port);
  std::string channelSlotName(int channel, const std::string& field) const;
  /// Inside a `for each` body, a variable of an instance outside it is an error.
  void checkInstanceLocal(const ast::NameExpr& name, std::uint32_t owner) const;

  const split::SplitProgram& program_;
  split::HostId host_;
  format::TreeSpec spec_;
  ExpressionLowering expressions_;
  std::map<std::string, std::int32_t> slots_;
  std::map<VarKey, std::int32_t> vars_;
  std::map<ParamKey, std::int32_t> param_slots_;
  std::map<ParamKey, ParamValue> param_values_;
  std::map<std::uint32_t, std::string> instance_names_;
  std::map<std::string, int> instance_counts_;
  int for_each_depth_ = 0;
  SourceName source_name_;
  SourceRange at_;  ///< The statement being lowered: the origin of the nodes opened now.
  std::map<FileId, std::uint32_t> source_index_;  ///< Into spec_.sources.
  std::set<std::uint32_t> body_instances_;  ///< tree instances entered inside a `for each` body
};

}  // namespace canopy::lower

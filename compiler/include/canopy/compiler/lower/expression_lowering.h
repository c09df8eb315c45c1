#pragma once
/// ExpressionLowering: checked `.task` expressions -> the runtime's expression bytecode.
///
/// Before: sema has typed every expression; the caller knows which blackboard slot or
///         constant each name stands for on the host being lowered (NameResolver).
/// After:  a format::Expression whose code verifyExpression accepts (Condition: leaves one
///         bool; Script: leaves nothing), with the `.task` text as its source. Sub-expressions
///         whose operands are all constants are folded; ints used as floats get `itof`.
/// Anything the stack machine cannot express throws LoweringError.

#include <optional>
#include <stdexcept>
#include <string>

#include "canopy/compiler/syntax/ast.h"
#include "canopy/format/expression.h"
#include "canopy/format/tree_spec.h"

namespace canopy::lower {

/// A construct of a checked program this backend cannot lower ("unsupported in this version").
struct LoweringError : std::runtime_error {
  LoweringError(SourceRange r, const std::string& message)
      : std::runtime_error(message), range(r) {}
  SourceRange range;
};

/// What a name means on the host being lowered: a slot, or a compile-time value.
struct NameBinding {
  std::int32_t slot = -1;
  std::optional<format::Value> constant;
};

class NameResolver {
 public:
  virtual ~NameResolver() = default;
  /// The binding of `name` as read by a node of tree instance `instance`.
  virtual NameBinding resolve(const ast::NameExpr& name, std::uint32_t instance) = 0;
  /// A slot holding `name`'s value, creating a read-only slot for an array constant (the
  /// stack machine indexes and measures arrays only in slots).
  virtual std::int32_t slotOf(const ast::NameExpr& name, std::uint32_t instance) = 0;
};

/// canopy's value type as the runtime's; throws for `T[][]` and robots.
format::ValueType runtimeType(const Type& type, SourceRange at);
/// `v` converted to `type` (an int where a float is expected).
format::Value convertValue(format::Value v, const Type& type);

class ExpressionLowering {
 public:
  ExpressionLowering(const format::BlackboardSpec& blackboard, NameResolver& names)
      : blackboard_(blackboard), names_(names) {}

  /// The value of `e` if it is a compile-time constant.
  std::optional<format::Value> fold(const ast::Expr& e, std::uint32_t instance);
  /// A Condition: leaves `e` (bool) on the stack.
  format::Expression condition(const ast::Expr& e, std::uint32_t instance);
  /// A Script: `target = value` for an assignable target (a variable or `array[i]`).
  format::Expression assignment(const ast::Expr& target, const ast::Expr& value,
                                std::uint32_t instance);
  /// Appends to `script` the code storing `value`, converted to `type`, into `slot`. An array
  /// is copied whole (`copy`) from the slot of the array variable or constant `value` names.
  void appendStore(format::Expression& script, std::int32_t slot, const Type& type,
                   const ast::Expr& value, std::uint32_t instance);
  /// Appends `copy to from`: array slot `from` copied whole into array slot `to`.
  static void appendSlotCopy(format::Expression& script, std::int32_t to, std::int32_t from);

 private:
  enum class Cell : std::uint8_t { Bool, Int, Float, String, Pose };
  Cell emit(const ast::Expr& e, std::uint32_t instance, format::Expression& out);
  void emitAs(const ast::Expr& e, const Type& type, std::uint32_t instance,
              format::Expression& out);
  void emitConstant(const format::Value& v, SourceRange at, format::Expression& out);
  Cell emitBinary(const ast::BinaryExpr& b, std::uint32_t instance, format::Expression& out);
  Cell emitCall(const ast::CallExpr& c, std::uint32_t instance, format::Expression& out);
  void emitStore(std::int32_t slot, SourceRange at, format::Expression& out, bool indexed);
  void appendCopy(format::Expression& script, std::int32_t slot, const ast::Expr& value,
                  std::uint32_t instance);
  std::int32_t arraySlot(const ast::Expr& e, std::uint32_t instance);

  const format::BlackboardSpec& blackboard_;
  NameResolver& names_;
};

}  // namespace canopy::lower

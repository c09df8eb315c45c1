#pragma once
/// The compile-time value of a checked expression: the one constant folder the lowering and
/// every emitter (`--emit=split`, `--emit=btcpp-xml`) share, so a constant has one value.
///
/// Before: sema has typed the expression (`Expr::type`, `NameExpr::symbol`, `CallExpr::target`).
/// After:  the value the runtime would compute, or nothing when the expression is not constant
///         or when evaluating it would fail the node at run time (docs/semantics.md, "Expression
///         failures": `/` or `%` by zero, `INT64_MIN / -1`, overflow in `+ - *`, `-`, `abs`, an
///         index out of range). Those stay unfolded, so the failure happens when the node runs.
///
/// The rules are the runtime's (engine/src/tree.cpp): integers exactly in int64; an int meeting
/// a float is converted to a double first; floats are IEEE doubles (`min`/`max` are
/// `fmin`/`fmax`); durations are integer nanoseconds, compared exactly, scaled and divided by
/// ints as integers; `x % -1` is 0; `len` counts a string's bytes or an array's elements;
/// strings compare bytewise.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "canopy/compiler/syntax/ast.h"

namespace canopy {

/// A compile-time value.
struct Constant {
  enum class Kind : std::uint8_t { Bool, Int, Float, String, Duration, Pose, Array, Robot };
  Kind kind = Kind::Bool;
  bool flag = false;            ///< Bool
  std::int64_t integer = 0;     ///< Int; Duration in nanoseconds
  double real = 0;              ///< Float
  std::string text;             ///< String; Robot: its name; Float: the literal's spelling, if any
  std::vector<Constant> items;  ///< Pose: x, y, yaw (Floats); Array: the elements

  static Constant ofBool(bool v);
  static Constant ofInt(std::int64_t v);
  static Constant ofFloat(double v, std::string spelling = {});
  static Constant ofString(std::string v);
  static Constant ofDuration(std::int64_t nanoseconds);
  static Constant ofPose(double x, double y, double yaw);

  bool operator==(const Constant& other) const;
};

/// The value a name stands for where it is read, or nothing when it is not constant there.
/// Without one, a `const` folds its initialiser and a robot is its name; the lowering gives
/// one that binds a tree's parameters to the arguments of the instance being lowered.
using NameConstants = std::function<std::optional<Constant>(const ast::NameExpr&)>;

/// The value of `e`, or nothing (see above).
std::optional<Constant> foldConstant(const ast::Expr& e, const NameConstants& names = {});

/// `v` in canopy's syntax: `true`, `-3`, `1.5`, `"a\"b"`, `250ms`, `Pose2D(1.0, 2.0, 0.0)`,
/// `[1, 2]`; a robot by its name.
std::string constantText(const Constant& v);

/// `v` as a value of `type`: an int (or the ints of an array) where floats are expected
/// becomes a float; anything else is returned unchanged.
Constant convertConstant(Constant v, const Type& type);

}  // namespace canopy

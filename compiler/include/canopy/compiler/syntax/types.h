#pragma once
/// The value types of .task programs.

#include <cstdint>
#include <string>

namespace canopy {

enum class TypeKind : std::uint8_t {
  Error,  ///< an expression that already failed to check; silences follow-on errors
  Void,   ///< the "value" of a node call used as a statement
  Bool,
  Int,
  Float,
  String,
  Duration,
  Pose2D,
  Opaque,  ///< a `type Name;` declared in a module, passed only through ports
  Robot,   ///< a robot of a given robot type (or of any type when `name` is empty)
};

struct Type {
  TypeKind kind = TypeKind::Error;
  std::uint8_t array_depth = 0;  ///< `T[]` is depth 1, `T[][]` depth 2
  std::string name;  ///< Opaque: the type's name; Robot: the robot type, or empty for any

  static Type error() { return {}; }
  static Type of(TypeKind k) { return Type{k, 0, {}}; }
  static Type named(TypeKind k, std::string n) { return Type{k, 0, std::move(n)}; }

  bool isError() const { return kind == TypeKind::Error; }
  bool isArray() const { return array_depth > 0; }
  bool isNumeric() const {
    return !isArray() && (kind == TypeKind::Int || kind == TypeKind::Float);
  }
  Type element() const {
    Type t = *this;
    --t.array_depth;
    return t;
  }
  Type arrayOf() const {
    Type t = *this;
    ++t.array_depth;
    return t;
  }
  /// `int`, `Pose2D[]`, `robot Turtle`.
  std::string str() const;
  friend bool operator==(const Type&, const Type&) = default;
};

/// Whether a value of type `from` may be used where `to` is expected: equal
/// types, an int where a float is expected, any robot where `robot` is expected.
bool assignable(const Type& from, const Type& to);

}  // namespace canopy

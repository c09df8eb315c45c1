#pragma once

#include <any>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace canopy::format {

/// All durations and time points in the runtime are nanoseconds. A time point is the
/// time since the origin of the Clock that produced it.
using Duration = std::chrono::nanoseconds;

/// A planar pose: position in metres, heading in radians.
struct Pose2D {
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;
  friend bool operator==(const Pose2D&, const Pose2D&) = default;
};

/// The element type of a blackboard slot, a port or an expression value.
/// Opaque values hold a user C++ type (e.g. a planner's `Path`) the runtime only moves around.
enum class BaseType : std::uint8_t { Bool, Int, Float, String, Duration, Pose2D, Opaque };

/// A value type: a base type, or an array of it (arrays of opaque values do not exist).
struct ValueType {
  BaseType base = BaseType::Bool;
  bool is_array = false;
  friend bool operator==(const ValueType&, const ValueType&) = default;
};

/// Spelling used by the tree format and the node manifest: bool int float string duration pose
/// opaque, with "[]" appended for arrays.
std::string typeName(ValueType type);
std::optional<ValueType> typeFromName(std::string_view name);

/// A value outside the blackboard: a slot's initial value, a constant port binding, a tree
/// parameter or a message field. Never used on the tick path.
class Value {
 public:
  using Storage =
      std::variant<std::monostate, bool, std::int64_t, double, std::string, Duration, Pose2D,
                   std::vector<bool>, std::vector<std::int64_t>, std::vector<double>,
                   std::vector<std::string>, std::vector<Duration>, std::vector<Pose2D>>;

  Value() = default;
  Value(bool v) : storage_(v) {}
  Value(int v) : storage_(std::int64_t{v}) {}
  Value(std::int64_t v) : storage_(v) {}
  Value(double v) : storage_(v) {}
  Value(const char* v) : storage_(std::string(v)) {}
  Value(std::string v) : storage_(std::move(v)) {}
  Value(Duration v) : storage_(v) {}
  Value(Pose2D v) : storage_(v) {}
  Value(std::vector<bool> v) : storage_(std::move(v)) {}
  Value(std::vector<std::int64_t> v) : storage_(std::move(v)) {}
  Value(std::vector<double> v) : storage_(std::move(v)) {}
  Value(std::vector<std::string> v) : storage_(std::move(v)) {}
  Value(std::vector<Duration> v) : storage_(std::move(v)) {}
  Value(std::vector<Pose2D> v) : storage_(std::move(v)) {}

  /// A default (zero, empty) value of a type; opaque types have no value (empty()).
  static Value zero(ValueType type);

  bool empty() const { return std::holds_alternative<std::monostate>(storage_); }
  /// The type held; nullopt when empty.
  std::optional<ValueType> type() const;

  template <class T>
  const T* get() const {
    return std::get_if<T>(&storage_);
  }
  const Storage& storage() const { return storage_; }

  friend bool operator==(const Value&, const Value&) = default;

 private:
  Storage storage_;
};

/// The value as the tree format writes a literal (tree_format.h): true 42 0.5 "text" 100ms
/// (1.0, 2.0, 0.5) [1, 2] [:int]; an empty value is "". What tools show a value as.
std::string formatValue(const Value& value);

/// Maps a C++ type to its ValueType, for typed ports. Specialise with CANOPY_OPAQUE_TYPE for a
/// user type that should travel through the blackboard as an opaque value.
template <class T>
struct TypeTraits;

#define CANOPY_DETAIL_TRAIT(T, BASE, ARRAY)                 \
  template <>                                               \
  struct TypeTraits<T> {                                    \
    static constexpr ValueType type{BaseType::BASE, ARRAY}; \
    static constexpr std::string_view opaque_name{};        \
  }
CANOPY_DETAIL_TRAIT(bool, Bool, false);
CANOPY_DETAIL_TRAIT(std::int64_t, Int, false);
CANOPY_DETAIL_TRAIT(double, Float, false);
CANOPY_DETAIL_TRAIT(std::string, String, false);
CANOPY_DETAIL_TRAIT(Duration, Duration, false);
CANOPY_DETAIL_TRAIT(Pose2D, Pose2D, false);
CANOPY_DETAIL_TRAIT(std::vector<bool>, Bool, true);
CANOPY_DETAIL_TRAIT(std::vector<std::int64_t>, Int, true);
CANOPY_DETAIL_TRAIT(std::vector<double>, Float, true);
CANOPY_DETAIL_TRAIT(std::vector<std::string>, String, true);
CANOPY_DETAIL_TRAIT(std::vector<Duration>, Duration, true);
CANOPY_DETAIL_TRAIT(std::vector<Pose2D>, Pose2D, true);
#undef CANOPY_DETAIL_TRAIT

}  // namespace canopy::format

/// Declares a user type as an opaque blackboard value named NAME (the name the compiler and the
/// manifest use). Use at global scope, once, in a header both the node and its users include.
#define CANOPY_OPAQUE_TYPE(TYPE, NAME)                                                            \
  template <>                                                                                     \
  struct canopy::format::TypeTraits<TYPE> {                                                       \
    static constexpr ::canopy::format::ValueType type{::canopy::format::BaseType::Opaque, false}; \
    static constexpr std::string_view opaque_name{NAME};                                          \
  }

#include "canopy/format/value.h"

#include <array>

namespace canopy::format {

namespace {
constexpr std::array<std::string_view, 7> kBaseNames = {"bool",     "int",  "float", "string",
                                                        "duration", "pose", "opaque"};
}

std::string typeName(ValueType type) {
  std::string name(kBaseNames[static_cast<int>(type.base)]);
  if (type.is_array) name += "[]";
  return name;
}

std::optional<ValueType> typeFromName(std::string_view name) {
  ValueType type;
  if (name.ends_with("[]")) {
    type.is_array = true;
    name.remove_suffix(2);
  }
  for (std::size_t i = 0; i < kBaseNames.size(); ++i) {
    if (kBaseNames[i] == name) {
      type.base = static_cast<BaseType>(i);
      if (type.is_array && type.base == BaseType::Opaque) return std::nullopt;
      return type;
    }
  }
  return std::nullopt;
}

Value Value::zero(ValueType type) {
  if (type.is_array) {
    switch (type.base) {
      case BaseType::Bool:
        return Value(std::vector<bool>{});
      case BaseType::Int:
        return Value(std::vector<std::int64_t>{});
      case BaseType::Float:
        return Value(std::vector<double>{});
      case BaseType::String:
        return Value(std::vector<std::string>{});
      case BaseType::Duration:
        return Value(std::vector<Duration>{});
      case BaseType::Pose2D:
        return Value(std::vector<Pose2D>{});
      case BaseType::Opaque:
        return Value();
    }
  }
  switch (type.base) {
    case BaseType::Bool:
      return Value(false);
    case BaseType::Int:
      return Value(std::int64_t{0});
    case BaseType::Float:
      return Value(0.0);
    case BaseType::String:
      return Value(std::string());
    case BaseType::Duration:
      return Value(Duration{0});
    case BaseType::Pose2D:
      return Value(Pose2D{});
    case BaseType::Opaque:
      return Value();
  }
  return Value();
}

std::optional<ValueType> Value::type() const {
  // The variant's alternatives are ordered: monostate, 6 scalars, 6 arrays (same base order).
  const std::size_t index = storage_.index();
  if (index == 0) return std::nullopt;
  if (index <= 6) return ValueType{static_cast<BaseType>(index - 1), false};
  return ValueType{static_cast<BaseType>(index - 7), true};
}

}  // namespace canopy::format

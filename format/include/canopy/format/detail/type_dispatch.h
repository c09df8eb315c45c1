#pragma once

#include <any>
#include <type_traits>

#include "canopy/format/value.h"

namespace canopy::format::detail {

/// Calls f(std::type_identity<T>{}) with the C++ type that stores values of `type`
/// (std::any for opaque values).
template <class F>
decltype(auto) visitType(ValueType type, F&& f) {
  if (type.is_array) {
    switch (type.base) {
      case BaseType::Bool:
        return f(std::type_identity<std::vector<bool>>{});
      case BaseType::Int:
        return f(std::type_identity<std::vector<std::int64_t>>{});
      case BaseType::Float:
        return f(std::type_identity<std::vector<double>>{});
      case BaseType::String:
        return f(std::type_identity<std::vector<std::string>>{});
      case BaseType::Duration:
        return f(std::type_identity<std::vector<Duration>>{});
      case BaseType::Pose2D:
        return f(std::type_identity<std::vector<Pose2D>>{});
      case BaseType::Opaque:
        break;
    }
  }
  switch (type.base) {
    case BaseType::Bool:
      return f(std::type_identity<bool>{});
    case BaseType::Int:
      return f(std::type_identity<std::int64_t>{});
    case BaseType::Float:
      return f(std::type_identity<double>{});
    case BaseType::String:
      return f(std::type_identity<std::string>{});
    case BaseType::Duration:
      return f(std::type_identity<Duration>{});
    case BaseType::Pose2D:
      return f(std::type_identity<Pose2D>{});
    case BaseType::Opaque:
      break;
  }
  return f(std::type_identity<std::any>{});
}

}  // namespace canopy::format::detail

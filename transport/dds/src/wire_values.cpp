#include "wire_values.h"

#include <fmt/format.h>

#include <type_traits>

namespace canopy::dds::detail {

using format::BaseType;
using format::Duration;
using format::Pose2D;
using format::Value;

namespace {

void append(canopy_wire::WireValue& w, bool v) {
  w.ints().push_back(v ? 1 : 0);
}
void append(canopy_wire::WireValue& w, std::int64_t v) {
  w.ints().push_back(v);
}
void append(canopy_wire::WireValue& w, double v) {
  w.floats().push_back(v);
}
void append(canopy_wire::WireValue& w, const std::string& v) {
  w.strings().push_back(v);
}
void append(canopy_wire::WireValue& w, Duration v) {
  w.ints().push_back(v.count());
}
void append(canopy_wire::WireValue& w, const Pose2D& v) {
  w.floats().insert(w.floats().end(), {v.x, v.y, v.yaw});
}

template <class T>
std::vector<T> elements(const canopy_wire::WireValue& w) {
  std::vector<T> out;
  if constexpr (std::is_same_v<T, bool>) {
    for (auto v : w.ints()) out.push_back(v != 0);
  } else if constexpr (std::is_same_v<T, std::int64_t>) {
    out = w.ints();
  } else if constexpr (std::is_same_v<T, double>) {
    out = w.floats();
  } else if constexpr (std::is_same_v<T, std::string>) {
    out = w.strings();
  } else if constexpr (std::is_same_v<T, Duration>) {
    for (auto v : w.ints()) out.emplace_back(v);
  } else {
    for (std::size_t i = 0; i + 2 < w.floats().size(); i += 3) {
      out.push_back(Pose2D{w.floats()[i], w.floats()[i + 1], w.floats()[i + 2]});
    }
  }
  return out;
}

// Elements on the wire per value of the type, and which sequence carries them.
std::size_t wireCount(const canopy_wire::WireValue& w, BaseType base) {
  switch (base) {
    case BaseType::Bool:
    case BaseType::Int:
    case BaseType::Duration:
      return w.ints().size() + (w.floats().empty() && w.strings().empty() ? 0 : 1000000);
    case BaseType::Float:
      return w.floats().size() + (w.ints().empty() && w.strings().empty() ? 0 : 1000000);
    case BaseType::String:
      return w.strings().size() + (w.ints().empty() && w.floats().empty() ? 0 : 1000000);
    case BaseType::Pose2D:
      if (!w.ints().empty() || !w.strings().empty() || w.floats().size() % 3 != 0) return 1000000;
      return w.floats().size() / 3;
    case BaseType::Opaque:
      break;
  }
  return 1000000;
}

template <class T>
Value decode(const canopy_wire::WireValue& w) {
  std::vector<T> all = elements<T>(w);
  if (w.is_array()) return Value(std::move(all));
  return Value(std::move(all.front()));
}

}  // namespace

canopy_wire::WireValue toWire(const Value& value) {
  canopy_wire::WireValue w;
  const auto type = value.type();
  // Opaque and empty values never leave a process: the compiler only puts typed slots in
  // channels, and an empty value travels as an empty int array the receiver rejects.
  if (!type) return w;
  w.base(static_cast<std::uint8_t>(type->base));
  w.is_array(type->is_array);
  std::visit(
      [&](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, std::monostate>) {
        } else if constexpr (requires { v.begin(); } && !std::is_same_v<T, std::string>) {
          for (const auto& e : v) append(w, static_cast<typename T::value_type>(e));
        } else {
          append(w, v);
        }
      },
      value.storage());
  return w;
}

std::optional<Value> fromWire(const canopy_wire::WireValue& w, std::string& reason) {
  if (w.base() >= static_cast<std::uint8_t>(BaseType::Opaque)) {
    reason = fmt::format("a value of unknown type {}", w.base());
    return std::nullopt;
  }
  const auto base = static_cast<BaseType>(w.base());
  const std::size_t n = wireCount(w, base);
  if (n == 1000000 || (!w.is_array() && n != 1)) {
    reason = fmt::format("a malformed {} value", format::typeName({base, w.is_array()}));
    return std::nullopt;
  }
  switch (base) {
    case BaseType::Bool:
      return decode<bool>(w);
    case BaseType::Int:
      return decode<std::int64_t>(w);
    case BaseType::Float:
      return decode<double>(w);
    case BaseType::String:
      return decode<std::string>(w);
    case BaseType::Duration:
      return decode<Duration>(w);
    case BaseType::Pose2D:
      return decode<Pose2D>(w);
    case BaseType::Opaque:
      break;
  }
  return std::nullopt;
}

std::vector<canopy_wire::WireValue> toWire(const std::vector<Value>& values) {
  std::vector<canopy_wire::WireValue> out;
  out.reserve(values.size());
  for (const Value& v : values) out.push_back(toWire(v));
  return out;
}

bool fromWire(const std::vector<canopy_wire::WireValue>& wire, std::vector<Value>& out,
              std::string& reason) {
  out.clear();
  out.reserve(wire.size());
  for (const auto& w : wire) {
    auto v = fromWire(w, reason);
    if (!v) return false;
    out.push_back(std::move(*v));
  }
  return true;
}

}  // namespace canopy::dds::detail

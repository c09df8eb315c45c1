#include "canopy/engine/user_node.h"

#include <fmt/format.h>

#include "canopy/format/tree_spec.h"

namespace canopy::engine {

namespace {
std::string typeText(ValueType type, std::string_view opaque) {
  return opaque.empty() ? typeName(type) : fmt::format("{}:{}", typeName(type), opaque);
}
}  // namespace

std::string NodeContext::unboundMessage(std::string_view port) const {
  return fmt::format("{}: port '{}' is not bound to a slot and has no usable value", path(), port);
}

NodeContext::Resolved NodeContext::resolve(std::string_view port, ValueType type,
                                           std::string_view opaque_name, bool writes) const {
  const PortInfo* declared = nullptr;
  for (const PortInfo& p : r_.declared_ports) {
    if (p.name == port) declared = &p;
  }
  if (!declared) {
    throw std::invalid_argument(fmt::format(
        "{}: the node asks for port '{}', which providedPorts() does not list", path(), port));
  }
  if (declared->type != type || declared->opaque_type != opaque_name) {
    throw std::invalid_argument(fmt::format("{}: port '{}' is declared {} but read as {}", path(),
                                            port, typeText(declared->type, declared->opaque_type),
                                            typeText(type, opaque_name)));
  }
  if (writes && declared->direction == PortDirection::Input) {
    throw std::invalid_argument(
        fmt::format("{}: port '{}' is an input and cannot be written", path(), port));
  }
  const PortBinding* binding = nullptr;
  for (const PortBinding& b : r_.spec.ports()) {
    if (b.port == port) binding = &b;
  }
  Resolved out;
  if (binding && binding->slot >= 0) {
    const ValueType slot_type = r_.blackboard.type(binding->slot);
    if (slot_type != type || r_.blackboard.opaqueType(binding->slot) != opaque_name) {
      throw std::invalid_argument(
          fmt::format("{}: port '{}' ({}) is bound to slot '{}' of type {}", path(), port,
                      typeText(type, opaque_name), r_.blackboard.name(binding->slot),
                      typeText(slot_type, r_.blackboard.opaqueType(binding->slot))));
    }
    out.slot = binding->slot;
    return out;
  }
  if (binding) {
    if (writes) {
      throw std::invalid_argument(
          fmt::format("{}: output port '{}' is bound to a constant", path(), port));
    }
    const auto held = binding->constant.type();
    const bool widened = type == ValueType{BaseType::Float, false} && held &&
                         *held == ValueType{BaseType::Int, false};
    if (!held || (*held != type && !widened)) {
      throw std::invalid_argument(fmt::format("{}: port '{}' ({}) is bound to a {} constant",
                                              path(), port, typeName(type),
                                              held ? typeName(*held) : "empty"));
    }
    out.constant = &binding->constant;
    return out;
  }
  if (writes) return out;  // an unbound output writes to scratch storage
  if (declared->default_value.empty()) throw std::invalid_argument(unboundMessage(port));
  out.constant = &declared->default_value;
  return out;
}

}  // namespace canopy::engine

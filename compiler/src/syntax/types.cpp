#include "canopy/compiler/syntax/types.h"

namespace canopy {

std::string Type::str() const {
  std::string s;
  switch (kind) {
    case TypeKind::Error:
      s = "<error>";
      break;
    case TypeKind::Void:
      s = "node";
      break;
    case TypeKind::Bool:
      s = "bool";
      break;
    case TypeKind::Int:
      s = "int";
      break;
    case TypeKind::Float:
      s = "float";
      break;
    case TypeKind::String:
      s = "string";
      break;
    case TypeKind::Duration:
      s = "duration";
      break;
    case TypeKind::Pose2D:
      s = "Pose2D";
      break;
    case TypeKind::Opaque:
      s = name;
      break;
    case TypeKind::Robot:
      s = name.empty() ? "robot" : name;
      break;
  }
  for (std::uint8_t i = 0; i < array_depth; ++i) s += "[]";
  return s;
}

bool assignable(const Type& from, const Type& to) {
  if (from.isError() || to.isError()) return true;
  if (from.array_depth != to.array_depth) return false;
  if (from.kind == to.kind) {
    if (from.kind == TypeKind::Robot) return to.name.empty() || from.name == to.name;
    return from.name == to.name;
  }
  return from.kind == TypeKind::Int && to.kind == TypeKind::Float;
}

}  // namespace canopy

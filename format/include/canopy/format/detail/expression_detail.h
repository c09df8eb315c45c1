#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "canopy/format/expression.h"

namespace canopy::format::detail {

/// verifyExpression, also returning the cell width each Pop removes (by instruction index).
int verifyExpression(const Expression& expr, const BlackboardSpec& blackboard, ExpressionUse use,
                     std::vector<std::int32_t>* pop_widths);

/// Why a CopyArray instruction does not fit `blackboard` (a slot missing, not an array, the two
/// of different types), or empty. The verifier's; the source slot, which CopyArray keeps in
/// `imm`, is part of an expression's shape and of the seal's fingerprint for that reason.
std::string copyArrayProblem(const Instr& in, const BlackboardSpec& blackboard);

/// Resolves a slot name to its index, or -1; `context` is the caller's.
struct SlotFinder {
  std::int32_t (*find)(void* context, std::string_view name) = nullptr;
  void* context = nullptr;
};

/// assembleExpression with slot names resolved by `finder` when it is set: the tree reader's
/// hash of the slot names instead of a linear search per operand.
Expression assembleExpression(std::string_view text, const BlackboardSpec& blackboard,
                              SlotFinder finder);

}  // namespace canopy::format::detail

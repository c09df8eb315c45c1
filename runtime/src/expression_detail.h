#pragma once

#include <cstdint>
#include <functional>
#include <string_view>
#include <vector>

#include "canopy/runtime/expression.h"

namespace canopy::runtime::detail {

/// verifyExpression, also returning the cell width each Pop removes (by instruction index).
int verifyExpression(const Expression& expr, const BlackboardSpec& blackboard, ExpressionUse use,
                     std::vector<std::int32_t>* pop_widths);

/// assembleExpression with slot names resolved by `find_slot` (an index, or -1) when given:
/// the tree reader's hash of the slot names instead of a linear search per operand.
Expression assembleExpression(std::string_view text, const BlackboardSpec& blackboard,
                              const std::function<std::int32_t(std::string_view)>& find_slot);

}  // namespace canopy::runtime::detail

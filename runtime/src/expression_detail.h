#pragma once

#include <vector>

#include "canopy/runtime/expression.h"

namespace canopy::runtime::detail {

/// verifyExpression, also returning the cell width each Pop removes (by instruction index).
int verifyExpression(const Expression& expr, const BlackboardSpec& blackboard, ExpressionUse use,
                     std::vector<std::int32_t>* pop_widths);

}  // namespace canopy::runtime::detail

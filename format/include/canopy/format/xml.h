#pragma once

/// XML text, for the files canopy writes as XML (BehaviorTree.CPP export, DDS Security documents,
/// JUnit results): one escaping rule.

#include <string>
#include <string_view>

namespace canopy::format {

/// `text` with & < > " ' replaced by their entities: safe in element text and in attributes
/// quoted either way.
std::string xmlEscape(std::string_view text);

}  // namespace canopy::format

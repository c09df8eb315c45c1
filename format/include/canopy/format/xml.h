#pragma once

/// XML text, for the files canopy writes as XML (BehaviorTree.CPP export, DDS Security documents,
/// JUnit results): one escaping rule.

#include <string>
#include <string_view>

namespace canopy::format {

/// `text` with & < > " ' and newline, tab and carriage return replaced by entities: safe in
/// element text and in attribute values quoted either way, whose line breaks then survive.
std::string xmlEscape(std::string_view text);

}  // namespace canopy::format

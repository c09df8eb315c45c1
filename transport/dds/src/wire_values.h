#pragma once

/// Conversion between canopy values and the generated WireValue; Fast DDS types stay in src/.

#include <optional>
#include <string>
#include <vector>

#include "canopy/format/value.h"
#include "canopy_action.h"

namespace canopy::dds::detail {

canopy_wire::WireValue toWire(const format::Value& value);
/// nullopt (with `reason` set) for a malformed value: unknown base type, wrong element count.
std::optional<format::Value> fromWire(const canopy_wire::WireValue& wire, std::string& reason);

std::vector<canopy_wire::WireValue> toWire(const std::vector<format::Value>& values);
bool fromWire(const std::vector<canopy_wire::WireValue>& wire, std::vector<format::Value>& out,
              std::string& reason);

}  // namespace canopy::dds::detail

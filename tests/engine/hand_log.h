#pragma once

/// Transition logs written byte by byte, for the reader's tests (transition_log_test.cpp,
/// transition_log_crash_test.cpp): the file format of engine/transition_log.h by hand.

#include <cstdint>
#include <string>
#include <string_view>

#include "canopy/engine/transition_log.h"

namespace canopy::engine {

/// A log written byte by byte: header of host "h" with nodes "root" and "root/body".
struct HandLog {
  std::string bytes = "CNPYTRC1";
  explicit HandLog(std::uint32_t version) {
    u32(version);
    str("h");
    u32(2);
    str("root");
    str("root/body");
  }
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) bytes += static_cast<char>((v >> (8 * i)) & 0xff);
  }
  void str(std::string_view s) {
    u32(static_cast<std::uint32_t>(s.size()));
    bytes += s;
  }
  void record(std::int64_t time, std::uint32_t node, std::uint8_t from, std::uint8_t to,
              std::uint16_t instance) {
    TransitionLog::Record r{time, node, from, to, instance};
    bytes.append(reinterpret_cast<const char*>(&r), sizeof r);
  }
  /// Declares instance `id` of node `foreach_node` for `robot`; `length` overrides the length.
  void declare(std::uint16_t id, std::uint32_t foreach_node, std::string_view robot,
               int length = -1) {
    const auto l = static_cast<std::uint16_t>(length < 0 ? 4 + robot.size() : length);
    record(0, TransitionLog::kDeclaration, static_cast<std::uint8_t>(l & 0xff),
           static_cast<std::uint8_t>(l >> 8), id);
    const std::size_t start = bytes.size();
    u32(foreach_node);
    bytes += robot;
    bytes.resize(start + (bytes.size() - start + 15) / 16 * 16, '\0');
  }
};

}  // namespace canopy::engine

#include "canopy/format/status.h"

#include <array>

namespace canopy::format {

namespace {
constexpr std::array<std::string_view, kNodeStatusCount> kNames = {"IDLE", "RUNNING", "SUCCESS",
                                                                   "FAILURE", "SKIPPED"};
constexpr std::array<char, kNodeStatusCount> kLetters = {'I', 'R', 'S', 'F', 'K'};
}  // namespace

std::string_view toString(NodeStatus status) {
  return kNames[static_cast<int>(status)];
}

char statusLetter(NodeStatus status) {
  return kLetters[static_cast<int>(status)];
}

std::optional<NodeStatus> statusFromLetter(char letter) {
  for (int i = 0; i < kNodeStatusCount; ++i) {
    if (kLetters[i] == letter) return static_cast<NodeStatus>(i);
  }
  return std::nullopt;
}

std::optional<NodeStatus> statusFromString(std::string_view text) {
  for (int i = 0; i < kNodeStatusCount; ++i) {
    if (kNames[i] == text) return static_cast<NodeStatus>(i);
  }
  return std::nullopt;
}

}  // namespace canopy::format

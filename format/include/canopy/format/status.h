#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

namespace canopy::format {

/// The result of ticking a node, and the state a node is in between ticks.
/// IDLE means "not started, or reset/halted"; the others have their BehaviorTree.CPP v4 meaning.
enum class NodeStatus : std::uint8_t {
  Idle = 0,
  Running = 1,
  Success = 2,
  Failure = 3,
  Skipped = 4
};

inline constexpr int kNodeStatusCount = 5;

/// "IDLE", "RUNNING", "SUCCESS", "FAILURE", "SKIPPED".
std::string_view toString(NodeStatus status);

/// One letter per status, used by compact traces: I R S F K.
char statusLetter(NodeStatus status);

/// Inverse of statusLetter; nullopt for any other character.
std::optional<NodeStatus> statusFromLetter(char letter);

/// Inverse of toString; nullopt for any other text.
std::optional<NodeStatus> statusFromString(std::string_view text);

inline constexpr bool isCompleted(NodeStatus s) {
  return s == NodeStatus::Success || s == NodeStatus::Failure;
}

}  // namespace canopy::format

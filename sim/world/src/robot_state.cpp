#include "canopy/sim/robot_state.h"

namespace canopy::sim {

const char* toString(NavState state) {
  switch (state) {
    case NavState::Idle:
      return "idle";
    case NavState::Planning:
      return "planning";
    case NavState::Following:
      return "following";
    case NavState::Spinning:
      return "spinning";
    case NavState::BackingUp:
      return "backing_up";
    case NavState::Off:
      return "off";
    case NavState::Blocked:
      return "blocked";
  }
  return "idle";
}

}  // namespace canopy::sim

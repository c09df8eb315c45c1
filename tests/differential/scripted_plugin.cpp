// The scripted leaves of engine/testing as a node plugin, so `canopy agent --plugin` can run
// generated programs over DDS (canopy_differential_dds).

#include "canopy/engine/registry.h"
#include "canopy/engine/testing/scripted_nodes.h"

namespace canopy::engine::testing {

CANOPY_REGISTER_NODE(ScriptedAction, "ScriptedAction", Any);
CANOPY_REGISTER_NODE(ScriptedSyncAction, "ScriptedSyncAction", Any);
CANOPY_REGISTER_NODE(ScriptedCondition, "ScriptedCondition", Any);

}  // namespace canopy::engine::testing

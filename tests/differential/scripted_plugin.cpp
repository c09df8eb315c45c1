// The scripted leaves of runtime/testing as a node plugin, so `canopy agent --plugin` can run
// generated programs over DDS (canopy_differential_dds).

#include "canopy/runtime/registry.h"
#include "canopy/runtime/testing/scripted_nodes.h"

namespace canopy::runtime::testing {

CANOPY_REGISTER_NODE(ScriptedAction, "ScriptedAction", Any);
CANOPY_REGISTER_NODE(ScriptedSyncAction, "ScriptedSyncAction", Any);
CANOPY_REGISTER_NODE(ScriptedCondition, "ScriptedCondition", Any);

}  // namespace canopy::runtime::testing

#pragma once

/// The engine ticks what the format describes. These names of canopy::format are the engine's
/// vocabulary too, so engine code and its users write `Value`, `TreeSpec` or `engine::Value`
/// alike; they are declared once, here, and every engine header that needs one includes this.

#include "canopy/format/status.h"
#include "canopy/format/tree_spec.h"
#include "canopy/format/value.h"

namespace canopy::engine {

using format::BaseType;
using format::BlackboardSpec;
using format::ChannelRole;
using format::ChannelSpec;
using format::Duration;
using format::Expression;
using format::ExpressionUse;
using format::Instr;
using format::KindCategory;
using format::KindInfo;
using format::KindParam;
using format::NodeKind;
using format::NodeSpec;
using format::NodeStatus;
using format::Op;
using format::ParamField;
using format::PortBinding;
using format::Pose2D;
using format::SlotSpec;
using format::SpecError;
using format::TreeBuilder;
using format::TreeSpec;
using format::TypeTraits;
using format::Value;
using format::ValueType;

using format::allKinds;
using format::isCompleted;
using format::kindInfo;
using format::kNodeStatusCount;
using format::statusFromLetter;
using format::typeName;

}  // namespace canopy::engine

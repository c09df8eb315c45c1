#pragma once

/// The participant the agent of this process runs on, shared with node plugins that publish
/// topics of their own (the simulator's telemetry): one DDS participant per process, because
/// discovery costs grow with the square of the number of participants on a domain.
///
/// The agent sets it once its participant exists, before it builds the tree (so plugin nodes
/// can take it in their constructors), and clears it after the tree is destroyed. A plugin keeps
/// the shared_ptr while it has entities on the participant and deletes its own entities before
/// releasing it; the participant is deleted with its last owner. Null in processes without an
/// agent (tests, tools, the simulator's launcher): a plugin then makes its own participant.

#include <memory>

#include "canopy/dds/participant.h"

namespace canopy::dds {

std::shared_ptr<DdsParticipant> processParticipant();
void setProcessParticipant(std::shared_ptr<DdsParticipant> participant);

}  // namespace canopy::dds

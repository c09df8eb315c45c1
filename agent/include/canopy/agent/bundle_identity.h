#pragma once

/// Which compilation an agent comes from, and what to say when two agents disagree. Agents meet
/// only if they run the same bundle: the digest is the SHA-256 of the bundle's manifest.json,
/// which holds the hash of every source and every tree file, so equal digests mean one
/// compilation. When digests differ, describeMismatch names the sources that differ and, where
/// the source file is on disk (relative to the working directory, as the compiler named it),
/// which side's bundle was compiled from an older text: that side is stale.

#include <filesystem>
#include <string>
#include <string_view>

#include "canopy/dds/presence.h"

namespace canopy::agent {

/// SHA-256 of DIR/manifest.json; throws format::BundleError when it cannot be read.
std::string bundleDigest(const std::filesystem::path& bundle_dir);

/// The DDS partition of the channels of a bundle: `<partition>.bundle-<first 16 hex digits of the
/// digest>` (`canopy` for an empty partition). Agents of different compilations therefore never
/// match each other's channels, so a planner never sends a stale robot work; only the presence
/// topic, in the plain partition, lets them see and explain each other.
std::string channelPartition(std::string_view partition, std::string_view digest);

/// One sentence for a refusal, e.g. "tasks.task differs (r1 3f2a9c01, tpu 77b0e4d2); the file on
/// disk matches tpu's: r1's bundle is stale, recompile it". `here` is this agent's announcement,
/// `there` the other's; the hosts' names come from them.
std::string describeMismatch(const dds::PresenceInfo& here, const dds::PresenceInfo& there);

}  // namespace canopy::agent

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

/// SHA-256 of DIR/manifest.json; throws runtime::BundleError when it cannot be read.
std::string bundleDigest(const std::filesystem::path& bundle_dir);

/// One sentence for a refusal, e.g. "tasks.task differs (r1 3f2a9c01, tpu 77b0e4d2); the file on
/// disk matches tpu's: r1's bundle is stale, recompile it". `here` is this agent's announcement,
/// `there` the other's; the hosts' names come from them.
std::string describeMismatch(const dds::PresenceInfo& here, const dds::PresenceInfo& there);

}  // namespace canopy::agent

#include "canopy/agent/bundle_identity.h"

#include <fmt/format.h>

#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "canopy/format/bundle.h"

namespace canopy::agent {

namespace {

std::string readFile(const std::filesystem::path& path, bool& ok) {
  std::ifstream in(path, std::ios::binary);
  ok = static_cast<bool>(in);
  std::stringstream buffer;
  if (ok) buffer << in.rdbuf();
  return buffer.str();
}

std::string shortHash(std::string_view sha) {
  return std::string(sha.substr(0, 8));
}

enum class Verdict { HereStale, ThereStale, BothStale, Unknown };

/// Compares one source that differs with its file on disk. The standard modules are embedded in
/// the compiler, so there is no file to compare them with.
Verdict judge(const std::string& path, const std::string& here, const std::string& there) {
  if (path.starts_with("std/")) return Verdict::Unknown;
  bool ok = false;
  const std::string text = readFile(path, ok);
  if (!ok) return Verdict::Unknown;
  const std::string disk = format::sha256Hex(text);
  if (disk == here) return Verdict::ThereStale;
  if (disk == there) return Verdict::HereStale;
  return Verdict::BothStale;
}

}  // namespace

std::string bundleDigest(const std::filesystem::path& bundle_dir) {
  bool ok = false;
  const std::string text = readFile(bundle_dir / "manifest.json", ok);
  if (!ok) throw format::BundleError("manifest.json", "cannot be read");
  return format::sha256Hex(text);
}

std::string channelPartition(std::string_view partition, std::string_view digest) {
  return fmt::format("{}.bundle-{}", partition.empty() ? "canopy" : partition,
                     digest.substr(0, 16));
}

std::string describeMismatch(const dds::PresenceInfo& here, const dds::PresenceInfo& there) {
  std::map<std::string, std::string> mine, theirs;
  for (const auto& s : here.sources) mine[s.path] = s.sha256;
  for (const auto& s : there.sources) theirs[s.path] = s.sha256;
  std::vector<std::string> differences;
  bool here_stale = false, there_stale = false, unknown = false;
  for (const auto& [path, sha] : mine) {
    const auto it = theirs.find(path);
    if (it == theirs.end()) {
      differences.push_back(fmt::format("{} is only in {}'s bundle", path, here.host));
      unknown = true;
      continue;
    }
    if (it->second == sha) continue;
    differences.push_back(fmt::format("{} differs ({} {}, {} {})", path, here.host, shortHash(sha),
                                      there.host, shortHash(it->second)));
    switch (judge(path, sha, it->second)) {
      case Verdict::HereStale:
        here_stale = true;
        break;
      case Verdict::ThereStale:
        there_stale = true;
        break;
      case Verdict::BothStale:
        here_stale = there_stale = true;
        break;
      case Verdict::Unknown:
        unknown = true;
        break;
    }
  }
  for (const auto& [path, sha] : theirs) {
    if (!mine.contains(path)) {
      differences.push_back(fmt::format("{} is only in {}'s bundle", path, there.host));
      unknown = true;
    }
  }
  std::string what;
  for (const auto& d : differences) what += (what.empty() ? "" : "; ") + d;
  if (differences.empty()) {
    return fmt::format(
        "the bundles differ (digest {} {}, {} {}) though their sources are the same: another "
        "compiler version or an edited bundle; recompile both",
        here.host, shortHash(here.digest), there.host, shortHash(there.digest));
  }
  std::string verdict;
  if (here_stale && there_stale) {
    verdict = "the files on disk match neither: both bundles are stale, recompile them";
  } else if (here_stale) {
    verdict = fmt::format("the file on disk matches {}'s: {}'s bundle is stale, recompile it",
                          there.host, here.host);
  } else if (there_stale) {
    verdict = fmt::format("the file on disk matches {}'s: {}'s bundle is stale, recompile it",
                          here.host, there.host);
  } else if (unknown) {
    verdict = "the sources are not on disk here to tell which side is stale; recompile both";
  }
  return what + "; " + verdict;
}

}  // namespace canopy::agent

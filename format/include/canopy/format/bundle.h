#pragma once

/// A compiled program on disk: what `canopy compile prog.task -o DIR` writes and every agent
/// loads. The format is in docs/bundle-format.md; in short:
///
///   DIR/manifest.json        hosts, robot types, channels with topics, fields and QoS, the
///                            SHA-256 of every source text and of every tree file
///   DIR/hosts/<host>.tree    one TreeSpec per host that runs a tree (tree_format.h)
///   DIR/types/<Type>.tree    one TreeSpec per open robot type; channel names start with `~`,
///                            which loading replaces with `/<robot name>`
///
/// Loading checks the format version, the hashes and that the tree agrees with the manifest
/// (host, tick period, channels: names, roles, field types). Any problem is a BundleError
/// naming the file, relative to the bundle directory.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "canopy/format/tree_spec.h"

namespace canopy::format {

inline constexpr std::uint32_t kBundleFormatVersion = 1;

struct BundleSource {
  std::string path;    ///< As the compiler named it (`patrol.task`, `std/nav.task`).
  std::string sha256;  ///< Lower-case hex of the source text.
  friend bool operator==(const BundleSource&, const BundleSource&) = default;
};

struct BundleHost {
  std::string name;
  std::string kind;         ///< "planner" or "robot".
  std::string robot_type;   ///< Robots only.
  Duration tick_period{0};  ///< The period the host's tree ticks at.
  std::string tree;         ///< `hosts/<name>.tree`, empty for a robot that serves nothing.
  std::string tree_sha256;  ///< Of the tree file's bytes; empty when there is no tree.
  friend bool operator==(const BundleHost&, const BundleHost&) = default;
};

struct BundleRobotType {
  std::string name;
  Duration tick_period{0};
  std::string recovery;  ///< The recovery tree's name, empty when there is none.
  bool open = false;     ///< Robots of the type may join at run time.
  std::string tree;      ///< `types/<name>.tree` for an open type that serves channels.
  std::string tree_sha256;
  friend bool operator==(const BundleRobotType&, const BundleRobotType&) = default;
};

/// One message field: a blackboard value of a channel's command or state.
struct BundleField {
  std::string name;
  ValueType type;
  std::string opaque_type;  ///< For opaque fields: the user type's name.
  friend bool operator==(const BundleField&, const BundleField&) = default;
};

/// DDS quality of service of a channel's three topics.
struct BundleQos {
  bool reliable = true;
  std::uint32_t keep_last = 1;
  bool transient_local = true;
  Duration liveliness_lease{2'000'000'000};
  friend bool operator==(const BundleQos&, const BundleQos&) = default;
};

struct BundleChannel {
  std::uint32_t index = 0;  ///< The paper's i, from 1.
  std::string name;         ///< The channel name both trees use: `/r1/navigate`, `~/spin`.
  std::string client;       ///< Host name.
  std::string server;       ///< Host name, or `each_<Type>` for an open type's robots.
  std::string command_topic, state_topic, status_topic;
  std::vector<BundleField> command;
  std::vector<BundleField> state;
  BundleQos qos;
  friend bool operator==(const BundleChannel&, const BundleChannel&) = default;
};

struct BundleManifest {
  std::uint32_t format = kBundleFormatVersion;
  std::string compiler;               ///< `canopy 0.1.0`.
  std::vector<BundleSource> sources;  ///< In load order: prelude, imports, the root file last.
  std::vector<BundleHost> hosts;      ///< The planner first, then robots in fleet order.
  std::vector<BundleRobotType> robot_types;  ///< Sorted by name.
  std::vector<BundleChannel> channels;       ///< By index.
  friend bool operator==(const BundleManifest&, const BundleManifest&) = default;
};

/// A problem with a bundle; what() is "<file>: <problem>", the file relative to the bundle.
class BundleError : public std::runtime_error {
 public:
  BundleError(std::string file, const std::string& problem);
  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

/// The manifest's JSON text: sorted keys, two-space indent, a final newline; deterministic.
std::string writeManifest(const BundleManifest& manifest);
/// Parses and checks the version and the fields' presence and types; throws BundleError
/// (file "manifest.json").
BundleManifest readManifest(std::string_view text);

/// Lower-case hex SHA-256 (FIPS 180-4) of `data`, computed by OpenSSL (libcrypto's EVP
/// interface, which picks the CPU's SHA extensions itself when it has them).
std::string sha256Hex(std::string_view data);

struct LoadedBundle {
  BundleManifest manifest;
  TreeSpec tree;
};

/// Reads DIR/manifest.json only.
BundleManifest loadManifest(const std::filesystem::path& dir);
/// The manifest and the tree of host `host`, checked against each other.
LoadedBundle loadBundle(const std::filesystem::path& dir, std::string_view host);
/// The manifest and the tree of open robot type `robot_type` for the robot `robot_name`: the
/// tree's host becomes the robot's name and `~` in channel names becomes `/<robot_name>`.
LoadedBundle loadBundleForRobot(const std::filesystem::path& dir, std::string_view robot_type,
                                std::string_view robot_name);

/// Where the bundle keeps a copy of manifest source `index` (`path` as the manifest names it):
/// `sources/<index + 1>-<file name>`, e.g. `sources/2-patrol.task`. The copies are for tools
/// that point at the program (`canopy monitor`'s node panel); an agent never reads them.
std::string bundleSourceFile(std::size_t index, std::string_view path);
/// The text of manifest source `index`, from the bundle's copy, if it is there and is the text
/// the bundle was compiled from (its SHA-256 is the manifest's); otherwise nullopt and the
/// reason in `why_not`.
std::optional<std::string> loadBundleSource(const std::filesystem::path& dir,
                                            const BundleManifest& manifest, std::size_t index,
                                            std::string& why_not);

}  // namespace canopy::format

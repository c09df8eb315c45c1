#include "canopy/format/bundle.h"

#include <fmt/format.h>
#include <openssl/evp.h>
#include <simdjson.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "canopy/format/channel_names.h"
#include "canopy/format/tree_format.h"
#include "text_util.h"

namespace canopy::format {

BundleError::BundleError(std::string file, const std::string& problem)
    : std::runtime_error(file + ": " + problem), file_(std::move(file)) {}

// ------------------------------------------------------------------ SHA-256

namespace {

/// SHA-256 fetched from OpenSSL's default provider once: EVP_sha256() would look the
/// algorithm up again on every call (OpenSSL 3's implicit fetch).
const EVP_MD* sha256Algorithm() {
  static const std::unique_ptr<EVP_MD, decltype(&EVP_MD_free)> kSha256(
      EVP_MD_fetch(nullptr, "SHA256", nullptr), &EVP_MD_free);
  if (!kSha256) throw std::runtime_error("OpenSSL has no SHA-256 (EVP_MD_fetch failed)");
  return kSha256.get();
}

}  // namespace

std::string sha256Hex(std::string_view data) {
  std::array<unsigned char, 32> digest{};
  unsigned int length = 0;
  if (EVP_Digest(data.data(), data.size(), digest.data(), &length, sha256Algorithm(), nullptr) !=
          1 ||
      length != digest.size()) {
    throw std::runtime_error("SHA-256: OpenSSL's EVP_Digest failed");
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out(2 * digest.size(), '0');
  for (std::size_t i = 0; i < digest.size(); ++i) {
    out[2 * i] = kHex[digest[i] >> 4];
    out[2 * i + 1] = kHex[digest[i] & 0xf];
  }
  return out;
}

// ------------------------------------------------------------------ manifest JSON

namespace {

using nlohmann::json;
constexpr const char* kManifestFile = "manifest.json";

json fieldsJson(const std::vector<BundleField>& fields) {
  json out = json::array();
  for (const BundleField& f : fields) {
    json j = {{"name", f.name}, {"type", typeName(f.type)}};
    if (!f.opaque_type.empty()) j["opaque_type"] = f.opaque_type;
    out.push_back(std::move(j));
  }
  return out;
}

json treeJson(const std::string& path) {
  return path.empty() ? json(nullptr) : json(path);
}

/// Reads the manifest's fields with errors that say which key is wrong, over simdjson's DOM
/// (docs/performance.md, "The manifest": it parses the 80 KB manifest of the 10,000-node
/// bench in a third of the time nlohmann-json's SAX parser takes with a handler that keeps
/// nothing). simdjson is strict RFC 8259: UTF-8 validated, no trailing commas, one value.
class ManifestReader {
 public:
  using Value = simdjson::dom::element;
  using Type = simdjson::dom::element_type;

  explicit ManifestReader(std::string_view text) {
    // A parser of its own (a reused one measured no faster: docs/performance.md); it copies
    // the text into a padded buffer, which simdjson's SIMD loads need.
    if (const auto error = parser_.parse(text.data(), text.size()).get(root_)) {
      fail(fmt::format("not valid JSON (truncated or corrupted?): {}",
                       simdjson::error_message(error)));
    }
  }

  [[noreturn]] static void fail(const std::string& problem) {
    throw BundleError(kManifestFile, problem);
  }

  Value root() const { return root_; }

  /// Member `key` of `j` (the first if repeated), when `j` is an object that has it.
  static std::optional<Value> member(Value j, const char* key) {
    simdjson::dom::object object;
    Value v;
    if (j.get(object) || object.at_key(key).get(v)) return std::nullopt;
    return v;
  }
  static bool has(Value j, const char* key) { return member(j, key).has_value(); }

  static Value at(Value j, const char* key, const std::string& where) {
    const std::optional<Value> v = member(j, key);
    if (!v) fail(fmt::format("{} has no `{}`", where, key));
    return *v;
  }
  static std::string text(Value j, const char* key, const std::string& where) {
    std::string_view s;
    if (at(j, key, where).get(s)) fail(fmt::format("{}: `{}` must be a string", where, key));
    return std::string(s);
  }
  static std::string optionalText(Value j, const char* key, const std::string& where) {
    const Value v = at(j, key, where);
    if (v.is_null()) return {};
    std::string_view s;
    if (v.get(s)) fail(fmt::format("{}: `{}` must be a string or null", where, key));
    return std::string(s);
  }
  /// A number written without fraction or exponent that fits in 64 bits.
  static std::int64_t integer(Value j, const char* key, const std::string& where) {
    std::int64_t i = 0;
    if (at(j, key, where).get(i)) fail(fmt::format("{}: `{}` must be an integer", where, key));
    return i;
  }
  static bool boolean(Value j, const char* key, const std::string& where) {
    bool b = false;
    if (at(j, key, where).get(b)) fail(fmt::format("{}: `{}` must be true or false", where, key));
    return b;
  }
  static simdjson::dom::array array(Value j, const char* key, const std::string& where) {
    simdjson::dom::array a;
    if (at(j, key, where).get(a)) fail(fmt::format("{}: `{}` must be an array", where, key));
    return a;
  }

  static std::vector<BundleField> fields(Value j, const char* key, const std::string& where) {
    std::vector<BundleField> out;
    const simdjson::dom::array items = array(j, key, where);
    if (items.size() == 0) return out;
    out.reserve(items.size());
    const std::string at_field = fmt::format("{} {} field", where, key);
    for (const Value f : items) {
      BundleField field;
      field.name = text(f, "name", at_field);
      std::string_view type;
      const std::optional<Value> type_at = member(f, "type");
      if (!type_at || type_at->get(type)) {
        text(f, "type", at_field + " `" + field.name + "`");  // fails, naming the field
      }
      const std::optional<ValueType> t = typeFromName(type);
      if (!t) fail(fmt::format("{} `{}` has unknown type `{}`", at_field, field.name, type));
      field.type = *t;
      if (has(f, "opaque_type")) field.opaque_type = text(f, "opaque_type", at_field);
      out.push_back(std::move(field));
    }
    return out;
  }

 private:
  simdjson::dom::parser parser_;
  Value root_;  ///< In parser_'s document.
};

}  // namespace

std::string writeManifest(const BundleManifest& m) {
  json sources = json::array();
  for (const BundleSource& s : m.sources)
    sources.push_back({{"path", s.path}, {"sha256", s.sha256}});
  json hosts = json::array();
  for (const BundleHost& h : m.hosts) {
    json j = {{"name", h.name},
              {"kind", h.kind},
              {"tick_ns", h.tick_period.count()},
              {"tree", treeJson(h.tree)},
              {"tree_sha256", treeJson(h.tree_sha256)}};
    if (!h.robot_type.empty()) j["robot_type"] = h.robot_type;
    hosts.push_back(std::move(j));
  }
  json types = json::array();
  for (const BundleRobotType& t : m.robot_types) {
    types.push_back({{"name", t.name},
                     {"tick_ns", t.tick_period.count()},
                     {"recovery", treeJson(t.recovery)},
                     {"open", t.open},
                     {"tree", treeJson(t.tree)},
                     {"tree_sha256", treeJson(t.tree_sha256)}});
  }
  json channels = json::array();
  for (const BundleChannel& c : m.channels) {
    channels.push_back(
        {{"index", c.index},
         {"name", c.name},
         {"client", c.client},
         {"server", c.server},
         {"topics",
          {{"command", c.command_topic}, {"state", c.state_topic}, {"status", c.status_topic}}},
         {"command", fieldsJson(c.command)},
         {"state", fieldsJson(c.state)},
         {"qos",
          {{"reliability", c.qos.reliable ? "reliable" : "best_effort"},
           {"history", "keep_last"},
           {"depth", c.qos.keep_last},
           {"durability", c.qos.transient_local ? "transient_local" : "volatile"},
           {"liveliness_lease_ns", c.qos.liveliness_lease.count()}}}});
  }
  json root = {{"canopy_bundle", m.format}, {"compiler", m.compiler},
               {"sources", sources},        {"hosts", hosts},
               {"robot_types", types},      {"channels", channels}};
  return root.dump(2) + "\n";
}

BundleManifest readManifest(std::string_view text) {
  const ManifestReader r(text);
  const ManifestReader::Value root = r.root();
  if (root.type() != ManifestReader::Type::OBJECT) {
    ManifestReader::fail("the manifest has no `canopy_bundle`");
  }
  BundleManifest m;
  const std::int64_t version = r.integer(root, "canopy_bundle", "the manifest");
  if (version != kBundleFormatVersion) {
    ManifestReader::fail(
        fmt::format("bundle format version {} is not supported (this runtime reads {})", version,
                    kBundleFormatVersion));
  }
  m.format = static_cast<std::uint32_t>(version);
  m.compiler = r.text(root, "compiler", "the manifest");
  for (const ManifestReader::Value s : r.array(root, "sources", "the manifest")) {
    m.sources.push_back({r.text(s, "path", "a source"), r.text(s, "sha256", "a source")});
  }
  for (const ManifestReader::Value h : r.array(root, "hosts", "the manifest")) {
    BundleHost host;
    host.name = r.text(h, "name", "a host");
    const std::string where = "host `" + host.name + "`";
    host.kind = r.text(h, "kind", where);
    if (host.kind != "planner" && host.kind != "robot") {
      ManifestReader::fail(
          fmt::format("{}: kind `{}` is neither planner nor robot", where, host.kind));
    }
    if (r.has(h, "robot_type")) host.robot_type = r.text(h, "robot_type", where);
    host.tick_period = Duration{r.integer(h, "tick_ns", where)};
    host.tree = r.optionalText(h, "tree", where);
    host.tree_sha256 = r.optionalText(h, "tree_sha256", where);
    m.hosts.push_back(std::move(host));
  }
  for (const ManifestReader::Value t : r.array(root, "robot_types", "the manifest")) {
    BundleRobotType type;
    type.name = r.text(t, "name", "a robot type");
    const std::string where = "robot type `" + type.name + "`";
    type.tick_period = Duration{r.integer(t, "tick_ns", where)};
    type.recovery = r.optionalText(t, "recovery", where);
    type.open = r.boolean(t, "open", where);
    type.tree = r.optionalText(t, "tree", where);
    type.tree_sha256 = r.optionalText(t, "tree_sha256", where);
    m.robot_types.push_back(std::move(type));
  }
  const simdjson::dom::array channels = r.array(root, "channels", "the manifest");
  m.channels.reserve(channels.size());
  for (const ManifestReader::Value c : channels) {
    BundleChannel ch;
    ch.index = static_cast<std::uint32_t>(r.integer(c, "index", "a channel"));
    const std::string where = fmt::format("channel {}", ch.index);
    ch.name = r.text(c, "name", where);
    ch.client = r.text(c, "client", where);
    ch.server = r.text(c, "server", where);
    const ManifestReader::Value topics = r.at(c, "topics", where);
    const std::string at_topics = where + " topics";
    ch.command_topic = r.text(topics, "command", at_topics);
    ch.state_topic = r.text(topics, "state", at_topics);
    ch.status_topic = r.text(topics, "status", at_topics);
    ch.command = r.fields(c, "command", where);
    ch.state = r.fields(c, "state", where);
    const ManifestReader::Value qos = r.at(c, "qos", where);
    const std::string at_qos = where + " qos";
    ch.qos.reliable = r.text(qos, "reliability", at_qos) == "reliable";
    ch.qos.keep_last = static_cast<std::uint32_t>(r.integer(qos, "depth", at_qos));
    ch.qos.transient_local = r.text(qos, "durability", at_qos) == "transient_local";
    ch.qos.liveliness_lease = Duration{r.integer(qos, "liveliness_lease_ns", at_qos)};
    m.channels.push_back(std::move(ch));
  }
  return m;
}

// ------------------------------------------------------------------ loading

namespace {

/// A file's bytes, read once into a buffer of its size that is not zeroed first (a string of
/// that size would be: a memset of the whole tree showed in the load profile).
class FileText {
 public:
  FileText(const std::filesystem::path& dir, const std::string& file) {
    std::ifstream in(dir / file, std::ios::binary | std::ios::ate);
    if (!in) throw BundleError(file, "cannot be read (missing?)");
    size_ = static_cast<std::size_t>(in.tellg());
    bytes_ = std::make_unique_for_overwrite<char[]>(size_);
    in.seekg(0);
    if (!in.read(bytes_.get(), static_cast<std::streamsize>(size_))) {
      throw BundleError(file, "cannot be read");
    }
  }
  std::string_view view() const { return {bytes_.get(), size_}; }

 private:
  std::unique_ptr<char[]> bytes_;
  std::size_t size_ = 0;
};

/// Whether the tree's channel slots have the manifest's field types, in order.
void checkFields(const std::string& file, const TreeSpec& tree, const ChannelSpec& ch,
                 const char* what, const std::vector<std::int32_t>& slots,
                 const std::vector<BundleField>& fields) {
  if (slots.size() != fields.size()) {
    throw BundleError(file, fmt::format("channel `{}` has {} {} values, the manifest {}", ch.name,
                                        slots.size(), what, fields.size()));
  }
  for (std::size_t i = 0; i < slots.size(); ++i) {
    const SlotSpec& s = tree.blackboard.slots[static_cast<std::size_t>(slots[i])];
    if (s.type != fields[i].type || s.opaque_type != fields[i].opaque_type) {
      throw BundleError(file, fmt::format("channel `{}` {} value {} (`{}`) is {}, the manifest "
                                          "says `{}` is {}",
                                          ch.name, what, i + 1, s.name, typeName(s.type),
                                          fields[i].name, typeName(fields[i].type)));
    }
  }
}

/// The tree file's channels must be exactly the manifest's channels of `host`.
void checkChannels(const std::string& file, const TreeSpec& tree, const BundleManifest& m,
                   std::string_view host) {
  std::size_t expected = 0;
  for (const BundleChannel& c : m.channels) {
    const bool client = c.client == host;
    if (!client && c.server != host) continue;
    // The writer declares a host's channels in manifest order: try that place first.
    const ChannelSpec* found = nullptr;
    if (expected < tree.channels.size() && tree.channels[expected].name == c.name) {
      found = &tree.channels[expected];
    } else {
      for (const ChannelSpec& ch : tree.channels) {
        if (ch.name == c.name) found = &ch;
      }
    }
    ++expected;
    if (!found) {
      throw BundleError(file,
                        fmt::format("has no channel `{}` (manifest channel {})", c.name, c.index));
    }
    const ChannelRole role = client ? ChannelRole::Client : ChannelRole::Server;
    if (found->role != role) {
      throw BundleError(file, fmt::format("channel `{}` is a {} here, the manifest says {}", c.name,
                                          found->role == ChannelRole::Client ? "client" : "server",
                                          client ? "client" : "server"));
    }
    const ChannelTopics topics = channelTopics(c.name);
    for (const auto& [topic, derived] :
         {std::pair{&c.command_topic, &topics.command}, std::pair{&c.state_topic, &topics.state},
          std::pair{&c.status_topic, &topics.status}}) {
      if (*topic != *derived) {
        throw BundleError(kManifestFile,
                          fmt::format("channel {} topic `{}` does not match the channel `{}` of {}",
                                      c.index, *topic, c.name, file));
      }
    }
    checkFields(file, tree, *found, "command", found->command_slots, c.command);
    checkFields(file, tree, *found, "state", found->state_slots, c.state);
  }
  if (tree.channels.size() != expected) {
    throw BundleError(file, fmt::format("has {} channels, the manifest gives this host {}",
                                        tree.channels.size(), expected));
  }
}

TreeSpec loadTree(const std::filesystem::path& dir, const std::string& file,
                  const std::string& sha256) {
  // One read into a buffer. Mapping the file instead was slower on these virtual machines
  // (2.1 -> 2.7 ms for the 10,000-node tree): page-table updates are calls to the hypervisor.
  const FileText file_text(dir, file);
  const std::string_view text = file_text.view();
  if (sha256Hex(text) != sha256) {
    throw BundleError(file, "SHA-256 does not match the manifest (edited, truncated or corrupted)");
  }
  try {
    return readTree(text);
  } catch (const SpecError& e) {
    throw BundleError(file, e.what());
  }
}

/// A tree's node origins name files of the manifest's sources.
void checkSources(const std::string& file, const TreeSpec& tree, const BundleManifest& m) {
  for (const std::string& source : tree.sources) {
    const bool listed = std::any_of(m.sources.begin(), m.sources.end(),
                                    [&](const BundleSource& s) { return s.path == source; });
    if (!listed) {
      throw BundleError(file,
                        fmt::format("names source `{}`, which the manifest does not list", source));
    }
  }
}

void checkHost(const std::string& file, const TreeSpec& tree, std::string_view host,
               Duration period) {
  if (tree.host != host) {
    throw BundleError(file, fmt::format("is the tree of host `{}`, not `{}`", tree.host, host));
  }
  if (tree.tick_period != period) {
    throw BundleError(file, fmt::format("ticks every {} ns, the manifest says {} ns",
                                        tree.tick_period.count(), period.count()));
  }
}

}  // namespace

BundleManifest loadManifest(const std::filesystem::path& dir) {
  return readManifest(FileText(dir, kManifestFile).view());
}

LoadedBundle loadBundle(const std::filesystem::path& dir, std::string_view host) {
  LoadedBundle out{loadManifest(dir), {}};
  const BundleHost* h = nullptr;
  for (const BundleHost& candidate : out.manifest.hosts) {
    if (candidate.name == host) h = &candidate;
  }
  if (!h) throw BundleError(kManifestFile, fmt::format("has no host `{}`", host));
  if (h->tree.empty()) {
    throw BundleError(kManifestFile,
                      fmt::format("host `{}` runs no tree (it serves no channel)", host));
  }
  out.tree = loadTree(dir, h->tree, h->tree_sha256);
  checkHost(h->tree, out.tree, host, h->tick_period);
  checkChannels(h->tree, out.tree, out.manifest, host);
  checkSources(h->tree, out.tree, out.manifest);
  return out;
}

LoadedBundle loadBundleForRobot(const std::filesystem::path& dir, std::string_view robot_type,
                                std::string_view robot_name) {
  LoadedBundle out{loadManifest(dir), {}};
  const BundleRobotType* t = nullptr;
  for (const BundleRobotType& candidate : out.manifest.robot_types) {
    if (candidate.name == robot_type) t = &candidate;
  }
  if (!t) throw BundleError(kManifestFile, fmt::format("has no robot type `{}`", robot_type));
  if (t->tree.empty()) {
    throw BundleError(kManifestFile,
                      fmt::format("robot type `{}` has no tree for robots that join", robot_type));
  }
  out.tree = loadTree(dir, t->tree, t->tree_sha256);
  const std::string each = "each_" + std::string(robot_type);
  checkHost(t->tree, out.tree, each, t->tick_period);
  checkChannels(t->tree, out.tree, out.manifest, each);
  checkSources(t->tree, out.tree, out.manifest);
  out.tree.host = std::string(robot_name);
  for (ChannelSpec& ch : out.tree.channels) ch.name = robotChannelName(ch.name, robot_name);
  return out;
}

std::string bundleSourceFile(std::size_t index, std::string_view path) {
  const std::size_t slash = path.rfind('/');
  const std::string_view name = slash == std::string_view::npos ? path : path.substr(slash + 1);
  return fmt::format("sources/{}-{}", index + 1, name);
}

std::optional<std::string> loadBundleSource(const std::filesystem::path& dir,
                                            const BundleManifest& manifest, std::size_t index,
                                            std::string& why_not) {
  if (index >= manifest.sources.size()) {
    why_not = fmt::format("the manifest lists {} sources", manifest.sources.size());
    return std::nullopt;
  }
  const BundleSource& s = manifest.sources[index];
  const std::string file = bundleSourceFile(index, s.path);
  std::ifstream in(dir / file, std::ios::binary);
  if (!in) {
    why_not = fmt::format("{} is not in the bundle", file);
    return std::nullopt;
  }
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (sha256Hex(text) != s.sha256) {
    why_not = fmt::format("{} is not the text `{}` was compiled from (its SHA-256 differs)", file,
                          s.path);
    return std::nullopt;
  }
  return text;
}

}  // namespace canopy::format

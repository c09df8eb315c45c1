#include "canopy/format/bundle.h"

#include <fmt/format.h>

#include <array>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "canopy/format/channel_names.h"
#include "canopy/format/tree_format.h"
#include "text_util.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <cpuid.h>
#include <immintrin.h>
#endif

namespace canopy::format {

BundleError::BundleError(std::string file, const std::string& problem)
    : std::runtime_error(file + ": " + problem), file_(std::move(file)) {}

// ------------------------------------------------------------------ SHA-256

namespace {

constexpr std::array<std::uint32_t, 64> kRoundConstants = {
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
    0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
    0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
    0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
    0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
    0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
    0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};

constexpr std::uint32_t rotr(std::uint32_t x, int n) {
  return (x >> n) | (x << (32 - n));
}

/// The portable block loop: the message schedule lives in a 16-word ring, filled as the rounds
/// need it.
void compressPortable(std::uint32_t* h, const unsigned char* data, std::size_t blocks) {
  for (; blocks > 0; --blocks, data += 64) {
    std::uint32_t w[16];
    for (int i = 0; i < 16; ++i) {
      w[i] = (std::uint32_t{data[4 * i]} << 24) | (std::uint32_t{data[4 * i + 1]} << 16) |
             (std::uint32_t{data[4 * i + 2]} << 8) | std::uint32_t{data[4 * i + 3]};
    }
    std::uint32_t a = h[0], b = h[1], c = h[2], d = h[3], e = h[4], f = h[5], g = h[6], k = h[7];
    for (int i = 0; i < 64; ++i) {
      if (i >= 16) {
        const std::uint32_t w15 = w[(i - 15) & 15], w2 = w[(i - 2) & 15];
        const std::uint32_t s0 = rotr(w15, 7) ^ rotr(w15, 18) ^ (w15 >> 3);
        const std::uint32_t s1 = rotr(w2, 17) ^ rotr(w2, 19) ^ (w2 >> 10);
        w[i & 15] += s0 + w[(i - 7) & 15] + s1;
      }
      const std::uint32_t t1 = k + (rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25)) + ((e & f) ^ (~e & g)) +
                               kRoundConstants[i] + w[i & 15];
      const std::uint32_t t2 =
          (rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22)) + ((a & b) ^ (a & c) ^ (b & c));
      k = g;
      g = f;
      f = e;
      e = d + t1;
      d = c;
      c = b;
      b = a;
      a = t1 + t2;
    }
    h[0] += a, h[1] += b, h[2] += c, h[3] += d, h[4] += e, h[5] += f, h[6] += g, h[7] += k;
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
/// The x86 SHA extensions (SHA-NI): four rounds per two sha256rnds2, the schedule from
/// sha256msg1/msg2. About 5-8x the portable loop; chosen at run time (cpuid), since a bundle
/// is loaded on whatever machine runs the agent.
__attribute__((target("sha,sse4.1,ssse3"))) void compressShaNi(std::uint32_t* h,
                                                               const unsigned char* data,
                                                               std::size_t blocks) {
  const __m128i byteswap = _mm_set_epi64x(0x0c0d0e0f08090a0bULL, 0x0405060700010203ULL);
  __m128i tmp = _mm_loadu_si128(reinterpret_cast<const __m128i*>(h));         // a b c d
  __m128i state1 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(h + 4));  // e f g h
  tmp = _mm_shuffle_epi32(tmp, 0xB1);
  state1 = _mm_shuffle_epi32(state1, 0x1B);
  __m128i state0 = _mm_alignr_epi8(tmp, state1, 8);  // ABEF
  state1 = _mm_blend_epi16(state1, tmp, 0xF0);       // CDGH
  for (; blocks > 0; --blocks, data += 64) {
    const __m128i abef = state0, cdgh = state1;
    __m128i m[4];
#pragma GCC unroll 16
    for (int group = 0; group < 16; ++group) {
      __m128i& cur = m[group & 3];
      if (group < 4) {
        cur = _mm_shuffle_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(data + 16 * group)),
                               byteswap);
      } else {
        // W[t] = s1(W[t-2]) + W[t-7] + s0(W[t-15]) + W[t-16], four lanes at a time.
        const __m128i& m1 = m[(group - 1) & 3];
        const __m128i& m2 = m[(group - 2) & 3];
        const __m128i& m3 = m[(group - 3) & 3];
        cur = _mm_sha256msg2_epu32(
            _mm_add_epi32(_mm_sha256msg1_epu32(cur, m3), _mm_alignr_epi8(m1, m2, 4)), m1);
      }
      __m128i msg = _mm_add_epi32(
          cur, _mm_loadu_si128(reinterpret_cast<const __m128i*>(&kRoundConstants[4 * group])));
      state1 = _mm_sha256rnds2_epu32(state1, state0, msg);
      msg = _mm_shuffle_epi32(msg, 0x0E);
      state0 = _mm_sha256rnds2_epu32(state0, state1, msg);
    }
    state0 = _mm_add_epi32(state0, abef);
    state1 = _mm_add_epi32(state1, cdgh);
  }
  tmp = _mm_shuffle_epi32(state0, 0x1B);        // FEBA
  state1 = _mm_shuffle_epi32(state1, 0xB1);     // DCHG
  state0 = _mm_blend_epi16(tmp, state1, 0xF0);  // DCBA
  state1 = _mm_alignr_epi8(state1, tmp, 8);     // HGFE
  _mm_storeu_si128(reinterpret_cast<__m128i*>(h), state0);
  _mm_storeu_si128(reinterpret_cast<__m128i*>(h + 4), state1);
}

bool cpuHasShaNi() {
  unsigned a = 0, b = 0, c = 0, d = 0;
  if (!__get_cpuid(1, &a, &b, &c, &d)) return false;
  const bool ssse3 = c & (1u << 9), sse41 = c & (1u << 19);
  if (!__get_cpuid_count(7, 0, &a, &b, &c, &d)) return false;
  return ssse3 && sse41 && (b & (1u << 29));
}
#endif

using CompressFn = void (*)(std::uint32_t*, const unsigned char*, std::size_t);

CompressFn pickCompress() {
#if defined(__x86_64__) && defined(__GNUC__)
  if (std::getenv("CANOPY_SHA256_PORTABLE") == nullptr && cpuHasShaNi()) return compressShaNi;
#endif
  return compressPortable;
}

std::string sha256With(CompressFn compress, std::string_view data) {
  std::uint32_t h[8] = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                        0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
  const auto* bytes = reinterpret_cast<const unsigned char*>(data.data());
  const std::size_t full = data.size() / 64;
  compress(h, bytes, full);
  // The tail, the 0x80 marker and the bit length, in one or two blocks.
  std::array<unsigned char, 128> tail{};
  const std::size_t rest = data.size() % 64;
  if (rest) std::memcpy(tail.data(), bytes + 64 * full, rest);
  tail[rest] = 0x80;
  const std::size_t blocks = rest < 56 ? 1 : 2;
  const std::uint64_t bits = static_cast<std::uint64_t>(data.size()) * 8;
  for (int i = 0; i < 8; ++i)
    tail[blocks * 64 - 1 - i] = static_cast<unsigned char>(bits >> (8 * i));
  compress(h, tail.data(), blocks);
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out(64, '0');
  for (int i = 0; i < 8; ++i) {
    for (int j = 0; j < 8; ++j) out[8 * i + j] = kHex[(h[i] >> (28 - 4 * j)) & 0xf];
  }
  return out;
}

const CompressFn kCompress = pickCompress();

}  // namespace

std::string sha256Hex(std::string_view data) {
  return sha256With(kCompress, data);
}

std::string sha256HexPortable(std::string_view data) {
  return sha256With(compressPortable, data);
}

bool sha256Accelerated() {
  return kCompress != compressPortable;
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

/// Reads the manifest's fields with errors that say which key is wrong. A value is its index
/// in the parsed document (detail::JsonDocument: one pass, strings viewed in the text).
class ManifestReader {
 public:
  using Kind = detail::JsonDocument::Kind;

  explicit ManifestReader(std::string_view text) {
    if (!doc_.parse(text)) fail("not valid JSON (truncated or corrupted?)");
  }

  [[noreturn]] static void fail(const std::string& problem) {
    throw BundleError(kManifestFile, problem);
  }

  const detail::JsonDocument::Value& value(std::uint32_t v) const { return doc_.at(v); }
  bool has(std::uint32_t j, const char* key) const { return doc_.member(j, key) != 0; }

  /// The children of array `v`, as indices.
  std::vector<std::uint32_t> elements(std::uint32_t v) const {
    std::vector<std::uint32_t> out;
    for (std::uint32_t c = v + 1; c < doc_.at(v).end; c = doc_.at(c).end) out.push_back(c);
    return out;
  }

  std::uint32_t at(std::uint32_t j, const char* key, const std::string& where) const {
    const std::uint32_t v = doc_.member(j, key);
    if (v == 0) fail(fmt::format("{} has no `{}`", where, key));
    return v;
  }
  std::string text(std::uint32_t j, const char* key, const std::string& where) const {
    const auto& v = doc_.at(at(j, key, where));
    if (v.kind != Kind::String) fail(fmt::format("{}: `{}` must be a string", where, key));
    return detail::JsonDocument::string(v);
  }
  std::string optionalText(std::uint32_t j, const char* key, const std::string& where) const {
    const auto& v = doc_.at(at(j, key, where));
    if (v.kind == Kind::Null) return {};
    if (v.kind != Kind::String) {
      fail(fmt::format("{}: `{}` must be a string or null", where, key));
    }
    return detail::JsonDocument::string(v);
  }
  std::int64_t integer(std::uint32_t j, const char* key, const std::string& where) const {
    const auto i = detail::JsonDocument::integer(doc_.at(at(j, key, where)));
    if (!i) fail(fmt::format("{}: `{}` must be an integer", where, key));
    return *i;
  }
  bool boolean(std::uint32_t j, const char* key, const std::string& where) const {
    const auto& v = doc_.at(at(j, key, where));
    if (v.kind != Kind::Bool) fail(fmt::format("{}: `{}` must be true or false", where, key));
    return v.flag;
  }
  std::vector<std::uint32_t> array(std::uint32_t j, const char* key,
                                   const std::string& where) const {
    const std::uint32_t v = at(j, key, where);
    if (doc_.at(v).kind != Kind::Array) fail(fmt::format("{}: `{}` must be an array", where, key));
    return elements(v);
  }

  std::vector<BundleField> fields(std::uint32_t j, const char* key,
                                  const std::string& where) const {
    std::vector<BundleField> out;
    const std::vector<std::uint32_t> items = array(j, key, where);
    if (items.empty()) return out;
    out.reserve(items.size());
    const std::string at_field = fmt::format("{} {} field", where, key);
    for (const std::uint32_t f : items) {
      BundleField field;
      field.name = text(f, "name", at_field);
      const std::uint32_t type_at = doc_.member(f, "type");
      const std::string type =
          type_at != 0 && doc_.at(type_at).kind == Kind::String
              ? detail::JsonDocument::string(doc_.at(type_at))
              : text(f, "type", at_field + " `" + field.name + "`");  // fails, naming the field
      const std::optional<ValueType> t = typeFromName(type);
      if (!t) fail(fmt::format("{} `{}` has unknown type `{}`", at_field, field.name, type));
      field.type = *t;
      if (has(f, "opaque_type")) field.opaque_type = text(f, "opaque_type", at_field);
      out.push_back(std::move(field));
    }
    return out;
  }

 private:
  detail::JsonDocument doc_;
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
  constexpr std::uint32_t root = 0;
  if (r.value(root).kind != ManifestReader::Kind::Object) {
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
  for (const std::uint32_t s : r.array(root, "sources", "the manifest")) {
    m.sources.push_back({r.text(s, "path", "a source"), r.text(s, "sha256", "a source")});
  }
  for (const std::uint32_t h : r.array(root, "hosts", "the manifest")) {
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
  for (const std::uint32_t t : r.array(root, "robot_types", "the manifest")) {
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
  const std::vector<std::uint32_t> channels = r.array(root, "channels", "the manifest");
  m.channels.reserve(channels.size());
  for (const std::uint32_t c : channels) {
    BundleChannel ch;
    ch.index = static_cast<std::uint32_t>(r.integer(c, "index", "a channel"));
    const std::string where = fmt::format("channel {}", ch.index);
    ch.name = r.text(c, "name", where);
    ch.client = r.text(c, "client", where);
    ch.server = r.text(c, "server", where);
    const std::uint32_t topics = r.at(c, "topics", where);
    const std::string at_topics = where + " topics";
    ch.command_topic = r.text(topics, "command", at_topics);
    ch.state_topic = r.text(topics, "state", at_topics);
    ch.status_topic = r.text(topics, "status", at_topics);
    ch.command = r.fields(c, "command", where);
    ch.state = r.fields(c, "state", where);
    const std::uint32_t qos = r.at(c, "qos", where);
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
  out.tree.host = std::string(robot_name);
  for (ChannelSpec& ch : out.tree.channels) ch.name = robotChannelName(ch.name, robot_name);
  return out;
}

}  // namespace canopy::format

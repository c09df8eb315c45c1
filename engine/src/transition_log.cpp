#include "canopy/engine/transition_log.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "canopy/engine/tree.h"

namespace canopy::engine {

namespace {

constexpr char kMagic[8] = {'C', 'N', 'P', 'Y', 'T', 'R', 'C', '1'};
constexpr std::uint32_t kVersion = 2;

void putU32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out += static_cast<char>((v >> (8 * i)) & 0xff);
}

void putString(std::string& out, std::string_view s) {
  putU32(out, static_cast<std::uint32_t>(s.size()));
  out += s;
}

}  // namespace

TransitionLog::TransitionLog(const std::string& path, const Tree& tree, std::size_t buffer_records)
    : buffer_(new Record[std::max<std::size_t>(buffer_records, 1)]),
      capacity_(std::max<std::size_t>(buffer_records, 1)) {
  static_assert(std::endian::native == std::endian::little, "records are written as in memory");
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) throw std::runtime_error(fmt::format("cannot open transition log '{}'", path));
  std::string header(kMagic, sizeof kMagic);
  putU32(header, kVersion);
  putString(header, tree.host());
  putU32(header, tree.size());
  for (std::uint32_t i = 0; i < tree.size(); ++i) putString(header, tree.path(i));
  std::fwrite(header.data(), 1, header.size(), file_);
}

TransitionLog::~TransitionLog() {
  flush();
  std::fclose(file_);
}

std::uint16_t TransitionLog::declareInstance(std::int64_t time, std::uint32_t foreach_node,
                                             std::string_view robot) {
  std::pair<std::uint32_t, std::string> key{foreach_node, std::string(robot)};
  const auto known = instances_.find(key);
  if (known != instances_.end()) return known->second;
  if (instances_.size() >= 0xFFFE) return 0xFFFF;
  const auto id = static_cast<std::uint16_t>(instances_.size() + 1);
  instances_.emplace(std::move(key), id);
  const std::size_t length = std::min<std::size_t>(4 + robot.size(), 0xFFFF);
  Record head{time, kDeclaration, static_cast<std::uint8_t>(length & 0xff),
              static_cast<std::uint8_t>(length >> 8), id};
  std::string bytes(sizeof head, '\0');
  std::memcpy(bytes.data(), &head, sizeof head);
  putU32(bytes, foreach_node);
  bytes.append(robot.substr(0, length - 4));
  bytes.resize((bytes.size() + sizeof(Record) - 1) / sizeof(Record) * sizeof(Record), '\0');
  // Rare (a robot joining): into the stdio buffer after the records buffered before it, no
  // flush to the file.
  writeBuffered();
  std::fwrite(bytes.data(), 1, bytes.size(), file_);
  written_ += bytes.size() / sizeof(Record);
  return id;
}

void TransitionLog::writeBuffered() {
  if (count_ == 0) return;
  std::fwrite(buffer_.get(), sizeof(Record), count_, file_);
  written_ += count_;
  count_ = 0;
}

void TransitionLog::flush() {
  writeBuffered();
  std::fflush(file_);
}

namespace {

class Reader {
 public:
  Reader(std::string_view bytes, std::string_view name) : bytes_(bytes), name_(name) {}

  void need(std::size_t n, std::string_view what) {
    if (bytes_.size() - pos_ < n) {
      throw std::runtime_error(
          fmt::format("{}: truncated at byte {} while reading {}", name_, pos_, what));
    }
  }
  std::uint32_t u32(std::string_view what) {
    need(4, what);
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) {
      v |= static_cast<std::uint32_t>(static_cast<unsigned char>(bytes_[pos_ + i])) << (8 * i);
    }
    pos_ += 4;
    return v;
  }
  std::string string(std::string_view what) {
    const std::uint32_t n = u32(what);
    need(n, what);
    std::string s(bytes_.substr(pos_, n));
    pos_ += n;
    return s;
  }
  std::string_view rest() const { return bytes_.substr(pos_); }
  std::size_t position() const { return pos_; }
  void skip(std::size_t n) { pos_ += n; }

 private:
  std::string_view bytes_;
  std::string_view name_;
  std::size_t pos_ = 0;
};

}  // namespace

void TraceSet::add(std::string_view bytes, std::string_view name) {
  Reader r(bytes, name);
  r.need(sizeof kMagic, "the magic number");
  if (std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0) {
    throw std::runtime_error(fmt::format("{}: not a canopy transition log", name));
  }
  r.skip(sizeof kMagic);
  const std::uint32_t version = r.u32("the version");
  if (version != kVersion && version != 1) {
    throw std::runtime_error(fmt::format("{}: log version {} is not supported", name, version));
  }
  TraceHost host;
  host.name = r.string("the host name");
  const std::uint32_t nodes = r.u32("the node count");
  host.paths.reserve(nodes);
  for (std::uint32_t i = 0; i < nodes; ++i) host.paths.push_back(r.string("a node path"));
  const std::string_view records = r.rest();
  if (records.size() % sizeof(TransitionLog::Record) != 0) {
    throw std::runtime_error(fmt::format("{}: the last record is truncated", name));
  }
  if (hosts_.size() >= 0xffff) throw std::runtime_error("too many hosts");
  const auto host_index = static_cast<std::uint16_t>(hosts_.size());
  std::vector<TraceRecord> added;
  added.reserve(records.size() / sizeof(TransitionLog::Record));
  constexpr std::size_t kRecord = sizeof(TransitionLog::Record);
  for (std::size_t at = 0; at < records.size(); at += kRecord) {
    TransitionLog::Record raw;
    std::memcpy(&raw, records.data() + at, sizeof raw);
    auto corrupt = [&] {
      return std::runtime_error(
          fmt::format("{}: record at byte {} is corrupt", name, r.position() + at));
    };
    if (raw.node == TransitionLog::kDeclaration && version >= 2) {
      const std::size_t length = raw.from | (std::size_t{raw.to} << 8);
      const std::size_t padded = (length + kRecord - 1) / kRecord * kRecord;
      if (length < 4 || raw.instance != host.instances.size() + 1 ||
          records.size() - at - kRecord < padded) {
        throw corrupt();
      }
      const std::string_view payload = records.substr(at + kRecord, length);
      std::uint32_t foreach_node = 0;
      for (int i = 0; i < 4; ++i) {
        foreach_node |= static_cast<std::uint32_t>(static_cast<unsigned char>(payload[i]))
                        << (8 * i);
      }
      if (foreach_node >= nodes) throw corrupt();
      host.instances.push_back({foreach_node, std::string(payload.substr(4))});
      at += padded;
      continue;
    }
    if (raw.node >= nodes || raw.from >= kNodeStatusCount || raw.to >= kNodeStatusCount ||
        (raw.instance != 0xFFFF && raw.instance > host.instances.size())) {
      throw corrupt();
    }
    added.push_back({Duration{raw.time}, host_index, raw.instance, raw.node,
                     static_cast<NodeStatus>(raw.from), static_cast<NodeStatus>(raw.to)});
  }
  hosts_.push_back(std::move(host));
  const std::size_t middle = records_.size();
  records_.insert(records_.end(), added.begin(), added.end());
  std::inplace_merge(records_.begin(), records_.begin() + static_cast<std::ptrdiff_t>(middle),
                     records_.end(),
                     [](const TraceRecord& a, const TraceRecord& b) { return a.time < b.time; });
}

TraceSet TraceSet::load(const std::vector<std::string>& files) {
  TraceSet set;
  for (const std::string& file : files) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw std::runtime_error(fmt::format("cannot open '{}'", file));
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    set.add(bytes, file);
  }
  return set;
}

int TraceSet::findHost(std::string_view name) const {
  for (std::size_t i = 0; i < hosts_.size(); ++i) {
    if (hosts_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

namespace {

/// `path` is `prefix` or lies below it.
bool atOrBelow(std::string_view path, std::string_view prefix) {
  return path == prefix ||
         (path.size() > prefix.size() && path.starts_with(prefix) && path[prefix.size()] == '/');
}

/// The robot an instance record is about ("?" for an id past the log's table).
std::string_view instanceRobot(const TraceHost& host, std::uint16_t instance) {
  return instance <= host.instances.size() ? std::string_view(host.instances[instance - 1].robot)
                                           : std::string_view("?");
}

}  // namespace

std::string TraceSet::path(const TraceRecord& record) const {
  const TraceHost& host = hosts_[record.host];
  const std::string& plain = host.paths[record.node];
  if (record.instance == 0) return plain;
  if (record.instance > host.instances.size()) return fmt::format("[?]{}", plain);
  const TraceInstance& inst = host.instances[record.instance - 1];
  const std::string& foreach_path = host.paths[inst.foreach_node];
  // The body's nodes lie below the ForEach: qualify the ForEach segment with the robot.
  if (!atOrBelow(plain, foreach_path)) return fmt::format("{}[{}]", plain, inst.robot);
  return fmt::format("{}[{}]{}", foreach_path, inst.robot, plain.substr(foreach_path.size()));
}

std::vector<TraceRecord> TraceSet::select(const TraceFilter& filter) const {
  std::vector<TraceRecord> out;
  for (const TraceRecord& r : records_) {
    if (r.time < filter.from || r.time > filter.to) continue;
    const TraceHost& host = hosts_[r.host];
    if (!filter.host.empty() && host.name != filter.host) continue;
    if (!filter.robot.empty() &&
        (r.instance == 0 || instanceRobot(host, r.instance) != filter.robot)) {
      continue;
    }
    if (!filter.node.empty() && !atOrBelow(host.paths[r.node], filter.node) &&
        (r.instance == 0 || !atOrBelow(path(r), filter.node))) {
      continue;
    }
    out.push_back(r);
  }
  return out;
}

std::vector<NodeStatus> TraceSet::stateAt(int host, Duration time, std::uint16_t instance) const {
  std::vector<NodeStatus> state(hosts_.at(static_cast<std::size_t>(host)).paths.size(),
                                NodeStatus::Idle);
  for (const TraceRecord& r : records_) {
    if (r.time > time) break;
    if (r.host == host && r.instance == instance) state[r.node] = r.to;
  }
  return state;
}

std::string TraceSet::format(const TraceRecord& record) const {
  const TraceHost& host = hosts_[record.host];
  const std::int64_t ns = record.time.count();
  return fmt::format("{:>6}.{:09}  {}  {}  {} -> {}", ns / 1'000'000'000,
                     (ns < 0 ? -ns : ns) % 1'000'000'000, host.name, path(record),
                     toString(record.from), toString(record.to));
}

std::string TraceSet::formatState(int host, Duration time) const {
  const TraceHost& h = hosts_[static_cast<std::size_t>(host)];
  std::string out;
  auto lines = [&](const std::vector<NodeStatus>& state, std::size_t first, std::size_t end,
                   std::size_t indent) {
    for (std::size_t i = first; i < end; ++i) {
      const std::string& path = h.paths[i];
      const auto depth = static_cast<std::size_t>(std::count(path.begin(), path.end(), '/'));
      const std::size_t slash = path.rfind('/');
      out += fmt::format("{}{}  {}\n", std::string(indent + depth * 2, ' '),
                         slash == std::string::npos ? path : path.substr(slash + 1),
                         toString(state[i]));
    }
  };
  lines(stateAt(host, time), 0, h.paths.size(), 0);
  // Each ForEach instance that had started by `time`: its body's nodes (those below the
  // ForEach, a contiguous range in pre-order).
  for (std::size_t k = 0; k < h.instances.size(); ++k) {
    const auto id = static_cast<std::uint16_t>(k + 1);
    bool started = false;
    for (const TraceRecord& r : records_) {
      if (r.time > time) break;
      if (r.host == host && r.instance == id) started = true;
      if (started) break;
    }
    if (!started) continue;
    const TraceInstance& inst = h.instances[k];
    const std::string& foreach_path = h.paths[inst.foreach_node];
    std::size_t end = inst.foreach_node + 1;
    while (end < h.paths.size() && atOrBelow(h.paths[end], foreach_path)) ++end;
    out += fmt::format("{}[{}]:\n", foreach_path, inst.robot);
    lines(stateAt(host, time, id), inst.foreach_node + 1, end, 2);
  }
  return out;
}

}  // namespace canopy::engine

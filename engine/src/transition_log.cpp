#include "canopy/engine/transition_log.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <pthread.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <tuple>

#include "canopy/engine/tree.h"

namespace canopy::engine {

namespace {

constexpr char kMagic[8] = {'C', 'N', 'P', 'Y', 'T', 'R', 'C', '1'};
constexpr std::uint32_t kVersion = 3;

void putU32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out += static_cast<char>((v >> (8 * i)) & 0xff);
}

void putString(std::string& out, std::string_view s) {
  putU32(out, static_cast<std::uint32_t>(s.size()));
  out += s;
}

}  // namespace

namespace {

/// write(2)s all of `parts`, again after a partial write or a signal. A failed write (a full
/// disk) loses those records, as a failed fwrite did.
void writeAll(int fd, iovec* parts, int count) {
  while (count > 0) {
    const ssize_t n = ::writev(fd, parts, count);
    if (n < 0) {
      if (errno == EINTR) continue;
      return;
    }
    auto left = static_cast<std::size_t>(n);
    while (count > 0 && left >= parts->iov_len) {
      left -= parts->iov_len;
      ++parts;
      --count;
    }
    if (count > 0) {
      parts->iov_base = static_cast<char*>(parts->iov_base) + left;
      parts->iov_len -= left;
    }
  }
}

}  // namespace

TransitionLog::TransitionLog(const std::string& path, const Tree& tree, std::size_t buffer_records)
    : ring_(new Record[std::bit_ceil(std::max<std::size_t>(buffer_records, 2))]),
      mask_(std::bit_ceil(std::max<std::size_t>(buffer_records, 2)) - 1),
      limit_(mask_ + 1) {
  static_assert(std::endian::native == std::endian::little, "records are written as in memory");
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(fmt::format("cannot open transition log '{}'", path));
  std::string header(kMagic, sizeof kMagic);
  putU32(header, kVersion);
  putString(header, tree.host());
  putU32(header, tree.size());
  for (std::uint32_t i = 0; i < tree.size(); ++i) putString(header, tree.path(i));
  iovec part{header.data(), header.size()};
  writeAll(fd_, &part, 1);
  const auto tick = std::chrono::duration_cast<std::chrono::milliseconds>(tree.tickPeriod());
  period_ = tick.count() > 0
                ? std::clamp(tick, std::chrono::milliseconds(1), std::chrono::milliseconds(1000))
                : std::chrono::milliseconds(100);
  writer_ = std::thread([this] {
    pthread_setname_np(pthread_self(), "canopy-log");
    writerLoop();
  });
}

TransitionLog::~TransitionLog() {
  {
    std::lock_guard lock(wake_mutex_);
    stop_ = true;
  }
  wake_.notify_one();
  writer_.join();
  writeOut();
  ::close(fd_);
}

void TransitionLog::writerLoop() {
  std::unique_lock lock(wake_mutex_);
  std::chrono::milliseconds sleep = period_;
  while (!stop_) {
    const bool napping = napping_.load();
    wake_.wait_for(lock, sleep, [&] { return stop_ || (napping && !napping_.load()); });
    if (stop_) break;
    if (napping && !napping_.load()) {
      // A tick with records woke it: look within a period, once that tick has ended.
      sleep = period_;
      continue;
    }
    // What the ticking thread has not written: the last tick of a tree that has gone quiet.
    lock.unlock();
    const bool pending =
        written_.load(std::memory_order_acquire) != published_.load(std::memory_order_acquire);
    writeOut();
    lock.lock();
    // A tree that stays quiet is looked at less and less often (its next records wake this).
    sleep = pending ? period_ : std::min(sleep * 2, kLongestNap);
    napping_.store(sleep > period_);
  }
}

void TransitionLog::writeOut() {
  std::lock_guard lock(write_mutex_);
  const std::uint64_t end = published_.load(std::memory_order_acquire);
  const std::uint64_t from = written_.load(std::memory_order_relaxed);
  if (from == end) return;
  const std::size_t first = from & mask_;
  const auto n = static_cast<std::size_t>(end - from);
  const std::size_t head = std::min(n, mask_ + 1 - first);
  iovec parts[2] = {{&ring_[first], head * sizeof(Record)},
                    {&ring_[0], (n - head) * sizeof(Record)}};
  writeAll(fd_, parts, n > head ? 2 : 1);
  writes_.fetch_add(1, std::memory_order_relaxed);
  written_.store(end, std::memory_order_release);
}

void TransitionLog::beginTick(std::int64_t time, std::size_t records) {
  if (napping_.load(std::memory_order_relaxed)) [[unlikely]] {
    // The first records after a quiet spell: the writer looks again within a period.
    std::lock_guard lock(wake_mutex_);
    napping_.store(false);
    wake_.notify_one();
  }
  if (time != tick_time_) {
    // The ticks before this one are complete: into the file with one write, unless the last
    // one was less than kBatch ago (a tree ticking back to back, as in a benchmark).
    tick_time_ = time;
    if (time - batch_start_ >= kBatch.count() &&
        written_.load(std::memory_order_acquire) != count_) {
      writeOut();
      batch_start_ = time;
    }
  }
  limit_ = written_.load(std::memory_order_acquire) + mask_ + 1;
  if (count_ + records > limit_) {
    writeOut();
    limit_ = count_ + mask_ + 1;
  }
}

void TransitionLog::appendItem(std::int64_t time, std::string_view bytes) {
  const std::size_t n = bytes.size() / sizeof(Record);
  if (time != tick_time_ || count_ + n > limit_) beginTick(time, std::min(n, mask_ + 1));
  if (n > mask_ + 1) {
    // More than the ring holds: after everything before it, straight to the file.
    writeOut();
    std::lock_guard lock(write_mutex_);
    iovec part{const_cast<char*>(bytes.data()), bytes.size()};
    writeAll(fd_, &part, 1);
    writes_.fetch_add(1, std::memory_order_relaxed);
    count_ += n;
    published_.store(count_, std::memory_order_release);
    written_.store(count_, std::memory_order_release);
    limit_ = count_ + mask_ + 1;
    return;
  }
  for (std::size_t i = 0; i < n; ++i) {
    std::memcpy(&ring_[(count_ + i) & mask_], bytes.data() + i * sizeof(Record), sizeof(Record));
  }
  count_ += n;
  published_.store(count_, std::memory_order_release);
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
  appendItem(time, bytes);  // rare: a robot joining
  return id;
}

void TransitionLog::message(std::int64_t time, MessageEvent event, std::uint8_t kind,
                            std::string_view channel, std::uint64_t goal_id, std::uint32_t node,
                            std::uint16_t instance) {
  auto known = channels_.find(channel);
  if (known == channels_.end()) {
    if (channels_.size() >= 0xFFFF) return;  // past 65,535 channels messages go unlogged
    const auto id = static_cast<std::uint16_t>(channels_.size());
    known = channels_.emplace(std::string(channel), id).first;
    const std::size_t length = std::min<std::size_t>(channel.size(), 0xFFFF);
    Record head{time, kChannelDeclaration, static_cast<std::uint8_t>(length & 0xff),
                static_cast<std::uint8_t>(length >> 8), id};
    std::string bytes(sizeof head, '\0');
    std::memcpy(bytes.data(), &head, sizeof head);
    bytes.append(channel.substr(0, length));
    bytes.resize((bytes.size() + sizeof(Record) - 1) / sizeof(Record) * sizeof(Record), '\0');
    appendItem(time, bytes);  // once per channel
  }
  const Record head{time, kMessage, static_cast<std::uint8_t>(event), kind, known->second};
  static_assert(sizeof(Record) == sizeof goal_id + sizeof node + sizeof instance + 2);
  char bytes[2 * sizeof(Record)] = {};
  std::memcpy(bytes, &head, sizeof head);
  std::memcpy(bytes + sizeof head, &goal_id, sizeof goal_id);
  std::memcpy(bytes + sizeof head + 8, &node, sizeof node);
  std::memcpy(bytes + sizeof head + 12, &instance, sizeof instance);
  appendItem(time, std::string_view(bytes, sizeof bytes));
}

void TransitionLog::flush() {
  writeOut();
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
  if (version < 1 || version > kVersion) {
    throw std::runtime_error(fmt::format("{}: log version {} is not supported", name, version));
  }
  TraceHost host;
  host.version = version;
  host.name = r.string("the host name");
  const std::uint32_t nodes = r.u32("the node count");
  host.paths.reserve(nodes);
  for (std::uint32_t i = 0; i < nodes; ++i) host.paths.push_back(r.string("a node path"));
  const std::string_view records = r.rest();
  if (hosts_.size() >= 0xffff) throw std::runtime_error("too many hosts");
  const auto host_index = static_cast<std::uint16_t>(hosts_.size());
  std::vector<TraceRecord> added;
  std::vector<TraceMessage> messages;
  std::vector<Placed> placed;
  added.reserve(records.size() / sizeof(TransitionLog::Record));
  constexpr std::size_t kRecord = sizeof(TransitionLog::Record);
  // Where the log stops: its end, or a record cut short by it (transition_log.h).
  const auto tear = [&](std::size_t at, std::string_view what) {
    host.torn =
        fmt::format("{}: the last record, at byte {}, is torn ({})", name, r.position() + at, what);
  };
  for (std::size_t at = 0; at < records.size(); at += kRecord) {
    if (records.size() - at < kRecord) {
      tear(at, fmt::format("{} of its {} bytes", records.size() - at, kRecord));
      break;
    }
    TransitionLog::Record raw;
    std::memcpy(&raw, records.data() + at, sizeof raw);
    auto corrupt = [&] {
      return std::runtime_error(
          fmt::format("{}: record at byte {} is corrupt", name, r.position() + at));
    };
    const auto cut = [&](std::size_t whole) {
      if (records.size() - at >= whole) return false;
      tear(at, fmt::format("{} of its {} bytes", records.size() - at, whole));
      return true;
    };
    if (raw.node == TransitionLog::kDeclaration && version >= 2) {
      const std::size_t length = raw.from | (std::size_t{raw.to} << 8);
      const std::size_t padded = (length + kRecord - 1) / kRecord * kRecord;
      if (length < 4 || raw.instance != host.instances.size() + 1) throw corrupt();
      if (cut(kRecord + padded)) break;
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
    if (raw.node == TransitionLog::kChannelDeclaration && version >= 3) {
      const std::size_t length = raw.from | (std::size_t{raw.to} << 8);
      const std::size_t padded = (length + kRecord - 1) / kRecord * kRecord;
      if (raw.instance != host.channels.size()) throw corrupt();
      if (cut(kRecord + padded)) break;
      host.channels.emplace_back(records.substr(at + kRecord, length));
      at += padded;
      continue;
    }
    if (raw.node == TransitionLog::kMessage && version >= 3) {
      if (raw.instance >= host.channels.size() ||
          raw.from > static_cast<std::uint8_t>(MessageEvent::ReceivedReply)) {
        throw corrupt();
      }
      if (cut(2 * kRecord)) break;
      const char* payload = records.data() + at + kRecord;
      TraceMessage m;
      m.time = Duration{raw.time};
      m.host = host_index;
      m.channel = raw.instance;
      m.event = static_cast<MessageEvent>(raw.from);
      m.kind = raw.to;
      std::memcpy(&m.goal_id, payload, sizeof m.goal_id);
      std::memcpy(&m.node, payload + 8, sizeof m.node);
      std::memcpy(&m.instance, payload + 12, sizeof m.instance);
      if (m.node >= nodes) throw corrupt();
      placed.push_back({added.size(), messages_.size() + messages.size()});
      messages.push_back(m);
      at += kRecord;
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
  transitions_.push_back(std::move(added));
  placed_.push_back(std::move(placed));
  messages_.insert(messages_.end(), messages.begin(), messages.end());
  merge();
}

namespace {

bool isSend(MessageEvent e) {
  return e == MessageEvent::SentCommand || e == MessageEvent::SentReply;
}

}  // namespace

void TraceSet::merge() {
  const std::size_t n = hosts_.size();
  // Each host's sequence of items: message k (k < placed) or the transition it reaches.
  // Item i of host h: the messages placed before transition t come first, then t.
  struct Item {
    bool message;
    std::size_t index;  ///< Into messages_ or transitions_[h].
    Duration time;
  };
  std::vector<std::vector<Item>> items(n);
  for (std::size_t h = 0; h < n; ++h) {
    const std::vector<TraceRecord>& t = transitions_[h];
    const std::vector<Placed>& p = placed_[h];
    items[h].reserve(t.size() + p.size());
    std::size_t m = 0;
    for (std::size_t k = 0; k <= t.size(); ++k) {
      for (; m < p.size() && p[m].before == k; ++m) {
        items[h].push_back({true, p[m].message, messages_[p[m].message].time});
      }
      if (k < t.size()) items[h].push_back({false, k, t[k].time});
    }
  }
  // Match every receipt with the send of another host: same channel name, same goal (its lower
  // 32 bits: a server's goal ids carry the client's session above them), command or reply of
  // the same kind, and the same count of such messages before it.
  using Key = std::tuple<std::string_view, std::uint32_t, bool, std::uint8_t, std::size_t>;
  std::map<Key, std::pair<std::size_t, std::size_t>> sends;  // -> (host, item)
  std::map<std::tuple<std::string_view, std::uint32_t, bool, std::uint8_t, bool>, std::size_t> seen;
  std::vector<std::vector<std::pair<std::size_t, std::size_t>>> cause(n);
  std::vector<std::vector<Key>> keys(n);
  for (std::size_t h = 0; h < n; ++h) {
    cause[h].assign(items[h].size(), {n, 0});
    keys[h].resize(items[h].size());
    for (std::size_t i = 0; i < items[h].size(); ++i) {
      if (!items[h][i].message) continue;
      const TraceMessage& m = messages_[items[h][i].index];
      const bool command =
          m.event == MessageEvent::SentCommand || m.event == MessageEvent::ReceivedCommand;
      const std::string_view channel = hosts_[h].channels[m.channel];
      const auto goal = static_cast<std::uint32_t>(m.goal_id);
      const std::size_t count = seen[{channel, goal, command, m.kind, isSend(m.event)}]++;
      keys[h][i] = Key{channel, goal, command, m.kind, count};
      if (isSend(m.event)) sends.emplace(keys[h][i], std::make_pair(h, i));
    }
  }
  matched_ = 0;
  inverted_ = 0;
  for (std::size_t h = 0; h < n; ++h) {
    for (std::size_t i = 0; i < items[h].size(); ++i) {
      if (!items[h][i].message || isSend(messages_[items[h][i].index].event)) continue;
      const auto s = sends.find(keys[h][i]);
      if (s == sends.end() || s->second.first == h) continue;  // no other host's send
      cause[h][i] = s->second;
      ++matched_;
      inverted_ += items[h][i].time < items[s->second.first][s->second.second].time;
    }
  }
  // Merge: a host's items in order; an item that takes in a message waits for its send. A
  // tick (a host's items of one time) is kept together unless it waits; otherwise the
  // smallest time first, equal times in host order.
  std::vector<std::size_t> head(n, 0);
  auto ready = [&](std::size_t h) {
    const auto [from, item] = cause[h][head[h]];
    return from == n || head[from] > item;
  };
  records_.clear();
  std::size_t left = 0;
  for (const auto& v : items) left += v.size();
  records_.reserve(left);
  std::size_t current = n;
  while (left > 0) {
    std::size_t pick = n;
    if (current < n && head[current] < items[current].size() && ready(current) &&
        items[current][head[current]].time == items[current][head[current] - 1].time) {
      pick = current;
    }
    const bool same_tick = pick != n;
    for (std::size_t g = 0; !same_tick && g < n; ++g) {
      if (head[g] >= items[g].size() || !ready(g)) continue;
      if (pick == n || items[g][head[g]].time < items[pick][head[pick]].time) pick = g;
    }
    // Only if the logs contradict each other (a cycle): the earliest waiting item.
    for (std::size_t g = 0; pick == n && g < n; ++g) {
      if (head[g] < items[g].size()) pick = g;
    }
    const Item& it = items[pick][head[pick]++];
    --left;
    current = pick;
    if (!it.message) records_.push_back(transitions_[pick][it.index]);
  }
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

std::vector<std::string> TraceSet::warnings() const {
  std::vector<std::string> out;
  for (const TraceHost& host : hosts_) {
    if (!host.torn.empty()) out.push_back(host.torn);
  }
  return out;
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
    if (r.host != host) continue;  // only a host's own times are in order
    if (r.time > time) break;
    if (r.instance == instance) state[r.node] = r.to;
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
      if (r.host != host) continue;
      if (r.time > time) break;
      if (r.instance == id) started = true;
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

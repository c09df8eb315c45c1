#pragma once

/// The transition log: every status change of every node of one host tree, cheap enough to
/// leave on, and durable: a process that is killed (SIGKILL, a crash) leaves a log that reads to
/// within one tick of its end (docs/traces.md, "Durability"). Appending is a 16-byte store into
/// a ring buffer. The records of a tick are written (one write(2)) when the next tick that logs
/// anything begins (ticks less than 1 ms apart together), and a thread of the log's own writes
/// whatever has waited for one tick period, so a quiet tree's last tick reaches the file too.
/// Nothing is formatted while ticking.
///
/// File format, version 3, all integers little-endian:
///
///   header   "CNPYTRC1"                       8 bytes magic
///            u32 version (3; versions 1 and 2, which have no instances / no messages, are
///            read too)
///            u32 host name length, then the name bytes
///            u32 node count N, then N times: u32 path length, path bytes   (node ids 0..N-1)
///   records  until end of file, 16 bytes each:
///            i64 time      nanoseconds on the tree's clock (sampled once per tick)
///            u32 node      node id (pre-order index)
///            u8  from      status before (0 IDLE, 1 RUNNING, 2 SUCCESS, 3 FAILURE, 4 SKIPPED)
///            u8  to        status after
///            u16 instance  0: the host's tree itself; k > 0: the ForEach instance declared
///                          as k (the node id is then the body node's id in the host's tree)
///   instance declarations, among the records, before the first record that uses them:
///            i64 time      when the instance started (or the log was attached)
///            u32 node      0xFFFFFFFF (marks a declaration)
///            u16 length    L of the payload
///            u16 instance  its id k, from 1
///            then the payload, zero-padded to a multiple of 16 bytes:
///            u32 the ForEach node's id, then L - 4 bytes: the robot's name
///   channel declarations (version 3), before the first message on the channel:
///            i64 time, u32 0xFFFFFFFD, u16 length L, u16 channel id c (from 0, in order),
///            then the channel's name (L bytes), zero-padded to a multiple of 16 bytes
///   messages (version 3): every command an action client sends and every reply a server
///   sends, and every one of them the other side takes in, where it happens among the
///   transitions; two records:
///            i64 time, u32 0xFFFFFFFE, u8 event (MessageEvent), u8 kind (a command:
///            GoalMessageKind, 0 START, 1 CANCEL; a reply: ReplyKind), u16 channel id
///            u64 goal id   as the engine saw it (the server's includes the client's session
///                          in the upper 32 bits; the lower 32 bits name the goal)
///            u32 node, u16 instance  the client or server node (as in a transition)
///            u16 0
///   end      the end of the file; a record or declaration cut short by it (a writer killed
///            inside a write, a file cut) is torn: readers read what comes before it
///            (TraceSet::warnings names its byte)
///
/// Each robot's instance of a `for each` body logs under the body's node ids, so the instance
/// says which robot a record is about; readers show its path as `<ForEach path>[robot]/...`
/// (`main/ForEach[t1]/Shuttle#1/go_to`), as runtime diagnostics do. Declaring an instance is
/// the only work a robot joining adds; a transition costs the same 16-byte store as before.
///
/// A file is one host; TraceSet::load merges several (one per host) in causal order: each
/// host's records in their own order, and a tick that takes in a command or a reply after the
/// tick of the other host that sent it (matched by channel name, goal id, kind and how many
/// such messages came before); otherwise by time. Timestamps alone do not give that order: a
/// tick's time is sampled once, when it first needs it, which may be after the tick sent a goal
/// or before it took in a reply that another host sent later.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "canopy/engine/vocabulary.h"

namespace canopy::engine {

class Tree;

/// What a message record says happened to a command or a reply.
enum class MessageEvent : std::uint8_t { SentCommand, ReceivedCommand, SentReply, ReceivedReply };

class TransitionLog {
 public:
  /// Creates (truncates) `path`, writes the header describing `tree` and starts the writing
  /// thread, which wakes every tick period of the tree (1 ms to 1 s; 100 ms without one). The
  /// ring holds `buffer_records` records (rounded up to a power of two); when it is full the
  /// appending thread writes it out itself. Throws std::runtime_error if the file cannot be
  /// opened. Attach with tree.setTransitionLog(this).
  TransitionLog(const std::string& path, const Tree& tree, std::size_t buffer_records = 4096);
  ~TransitionLog();
  TransitionLog(const TransitionLog&) = delete;
  TransitionLog& operator=(const TransitionLog&) = delete;

  /// From the ticking thread only, as every other member but flush().
  void append(std::int64_t time, std::uint32_t node, NodeStatus from, NodeStatus to,
              std::uint16_t instance = 0) {
    if (time != tick_time_ || count_ == limit_) [[unlikely]]
      beginTick(time, 1);
    ring_[count_ & mask_] = Record{time, node, static_cast<std::uint8_t>(from),
                                   static_cast<std::uint8_t>(to), instance};
    published_.store(++count_, std::memory_order_release);
  }
  /// The instance id of robot `robot`'s instance of ForEach node `foreach_node`, declared in
  /// the log the first time the pair is seen (a robot that rejoins keeps its id). Called when a
  /// ForEach starts an instance, never per tick. Past 65,535 pairs the id is 0xFFFF, shown as
  /// an unnamed instance.
  std::uint16_t declareInstance(std::int64_t time, std::uint32_t foreach_node,
                                std::string_view robot);
  /// A command or reply sent or taken in on `channel` by node `node` (of ForEach instance
  /// `instance`, 0 for the host's tree); `kind` is the GoalMessageKind or ReplyKind. Called
  /// once per message, never per tick; a channel is declared the first time it is seen.
  void message(std::int64_t time, MessageEvent event, std::uint8_t kind, std::string_view channel,
               std::uint64_t goal_id, std::uint32_t node, std::uint16_t instance);
  /// Writes every record appended so far to the file (the kernel's; a killed process loses
  /// none of them).
  void flush();
  std::uint64_t recordCount() const { return count_; }
  /// write(2) calls so far: about one per tick that logged anything.
  std::uint64_t writeCount() const { return writes_.load(std::memory_order_relaxed); }

  struct Record {
    std::int64_t time;
    std::uint32_t node;
    std::uint8_t from;
    std::uint8_t to;
    std::uint16_t instance;
  };
  static_assert(sizeof(Record) == 16);
  static constexpr std::uint32_t kDeclaration = 0xFFFFFFFF;
  static constexpr std::uint32_t kMessage = 0xFFFFFFFE;
  static constexpr std::uint32_t kChannelDeclaration = 0xFFFFFFFD;

 private:
  /// A new tick (its `time` differs from the last record's): writes the ticks before it. Also
  /// when the ring has no room for `records` more: waits for nothing, writes it out.
  void beginTick(std::int64_t time, std::size_t records);
  /// Appends whole records (a declaration or message) to the ring, or straight to the file
  /// when they are more than it holds.
  void appendItem(std::int64_t time, std::string_view bytes);
  /// Writes the published records not yet written (either thread; serialised by write_mutex_).
  void writeOut();
  void writerLoop();

  std::map<std::pair<std::uint32_t, std::string>, std::uint16_t> instances_;
  std::map<std::string, std::uint16_t, std::less<>> channels_;
  int fd_ = -1;
  std::unique_ptr<Record[]> ring_;
  std::size_t mask_ = 0;  ///< Ring size - 1.
  // Record counts since the log began: appended (the ticking thread's), published to the
  // writers, written to the file. The ring holds [written_, count_); limit_ is how far the
  // ticking thread may append before it must look at written_ again.
  std::uint64_t count_ = 0;
  std::uint64_t limit_ = 0;
  std::int64_t tick_time_ = INT64_MIN;
  std::int64_t batch_start_ = INT64_MIN / 2;  ///< The time of the last write at a new tick.
  /// Ticks that begin closer together than this (tree time) are written together: a write(2)
  /// per tick of a tree ticking back to back costs more than the tree.
  static constexpr std::chrono::nanoseconds kBatch = std::chrono::milliseconds(1);
  std::atomic<std::uint64_t> published_{0};
  std::atomic<std::uint64_t> written_{0};
  std::atomic<std::uint64_t> writes_{0};
  std::mutex write_mutex_;
  std::mutex wake_mutex_;
  std::condition_variable wake_;
  bool stop_ = false;  ///< Guarded by wake_mutex_.
  /// The writer found nothing to write last time and sleeps longer (up to kLongestNap): the next
  /// tick with records wakes it, so a quiet tree's log costs no wake-ups per period. Set under
  /// wake_mutex_; the ticking thread reads it without, and takes the mutex only when it is set.
  std::atomic<bool> napping_{false};
  static constexpr std::chrono::milliseconds kLongestNap{1000};
  std::chrono::milliseconds period_{100};
  std::thread writer_;
};

struct TraceRecord {
  Duration time{0};
  std::uint16_t host = 0;
  std::uint16_t instance = 0;  ///< 0: the host's tree; else TraceHost::instances[instance - 1].
  std::uint32_t node = 0;
  NodeStatus from = NodeStatus::Idle;
  NodeStatus to = NodeStatus::Idle;
};

/// One robot's instance of a ForEach body.
struct TraceInstance {
  std::uint32_t foreach_node = 0;
  std::string robot;
};

/// A message record: a command or reply sent or taken in (log version 3).
struct TraceMessage {
  Duration time{0};
  std::uint16_t host = 0;
  std::uint16_t channel = 0;  ///< TraceHost::channels[channel].
  MessageEvent event = MessageEvent::SentCommand;
  std::uint8_t kind = 0;  ///< GoalMessageKind for commands, ReplyKind for replies.
  std::uint64_t goal_id = 0;
  std::uint32_t node = 0;
  std::uint16_t instance = 0;
};

struct TraceHost {
  std::string name;
  std::vector<std::string> paths;        ///< By node id.
  std::vector<TraceInstance> instances;  ///< By instance id - 1.
  std::vector<std::string> channels;     ///< By channel id (log version 3).
  std::uint32_t version = 0;             ///< The file's log format version.
  /// Empty, or what was cut off the end of the file: "r3.trace: the last record, at byte 1234,
  /// is torn (7 of its 16 bytes)". The records before it are read.
  std::string torn;
};

/// Which records to keep. Empty strings match everything; `node` matches a path and every
/// path below it ("root/nav" keeps "root/nav" and "root/nav/move", not "root/navx"), the
/// instance-qualified path of a ForEach instance's records too ("main/ForEach[t1]" keeps robot
/// t1's instance); `robot` keeps only the records of that robot's ForEach instances.
struct TraceFilter {
  std::string host;
  std::string node;
  std::string robot;
  Duration from = Duration::min();
  Duration to = Duration::max();
};

/// The reading side, behind `canopy trace LOG...`: load, filter, print, and the state of the
/// tree at a chosen moment.
class TraceSet {
 public:
  /// Reads and merges log files. Throws std::runtime_error naming the file and the problem; a
  /// torn last record (a writer killed while storing it, a file cut short) is no error: the
  /// records before it are read, and warnings() says what was cut off.
  static TraceSet load(const std::vector<std::string>& files);
  /// Parses one file's bytes (`name` is used in error messages).
  void add(std::string_view bytes, std::string_view name);

  const std::vector<TraceHost>& hosts() const { return hosts_; }
  /// TraceHost::torn of every host whose log ends in a torn record.
  std::vector<std::string> warnings() const;
  /// All records in causal order (see the file format above): each host's in file order, a
  /// tick that took in another host's command or reply after the tick that sent it, otherwise
  /// by time (equal times keep file order). Times of different hosts may therefore go back.
  const std::vector<TraceRecord>& records() const { return records_; }
  /// Every host's message records, host by host in file order.
  const std::vector<TraceMessage>& messages() const { return messages_; }
  /// Receipts matched to the send of another host's log (the edges the order follows).
  std::size_t matchedMessages() const { return matched_; }
  /// Of those, the receipts whose tick is stamped earlier than the sending tick: where a merge
  /// by time would show the effect before its cause.
  std::size_t receiptsBeforeTheirSend() const { return inverted_; }
  std::vector<TraceRecord> select(const TraceFilter& filter) const;
  /// Host index by name, or -1.
  int findHost(std::string_view name) const;
  /// Status of each node of `host` after every transition at or before `time`; with
  /// `instance` > 0, of that ForEach instance's nodes (the others stay IDLE).
  std::vector<NodeStatus> stateAt(int host, Duration time, std::uint16_t instance = 0) const;

  /// The record's node path; for a ForEach instance `<ForEach path>[robot]/<rest>`.
  std::string path(const TraceRecord& record) const;
  /// "   1.250000000  robot1  root/seq/move  RUNNING -> SUCCESS"
  std::string format(const TraceRecord& record) const;
  /// One line per node, indented by depth: "root/seq  RUNNING"; then, for every ForEach
  /// instance started by `time`, its body's nodes under a line "<ForEach path>[robot]".
  std::string formatState(int host, Duration time) const;

 private:
  void merge();  ///< Rebuilds records_ from every host's own sequence.

  /// One host's records and messages in file order: message m of the host comes before the
  /// host's transition `before` (its index in transitions_[host]).
  struct Placed {
    std::size_t before;
    std::size_t message;  ///< Index into messages_.
  };
  std::vector<TraceHost> hosts_;
  std::vector<std::vector<TraceRecord>> transitions_;  ///< By host, in file order.
  std::vector<std::vector<Placed>> placed_;            ///< By host, in file order.
  std::vector<TraceRecord> records_;
  std::vector<TraceMessage> messages_;
  std::size_t matched_ = 0;
  std::size_t inverted_ = 0;
};

}  // namespace canopy::engine

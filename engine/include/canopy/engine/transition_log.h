#pragma once

/// The transition log: every status change of every node of one host tree, cheap enough to
/// leave on. Appending is a 16-byte store into a buffer; the buffer is written out with one
/// fwrite when full, on flush() and on destruction. Nothing is formatted while ticking.
///
/// File format, version 2, all integers little-endian:
///
///   header   "CNPYTRC1"                       8 bytes magic
///            u32 version (2; version 1 files, which have no instances, are read too)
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
///
/// Each robot's instance of a `for each` body logs under the body's node ids, so the instance
/// says which robot a record is about; readers show its path as `<ForEach path>[robot]/...`
/// (`main/ForEach[t1]/Shuttle#1/go_to`), as runtime diagnostics do. Declaring an instance is
/// the only work a robot joining adds; a transition costs the same 16-byte store as before.
///
/// A file is one host; TraceSet::load merges several (one per host) by time.

#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "canopy/engine/vocabulary.h"

namespace canopy::engine {

class Tree;

class TransitionLog {
 public:
  /// Creates (truncates) `path` and writes the header describing `tree`. Throws
  /// std::runtime_error if the file cannot be opened. Attach with tree.setTransitionLog(this).
  TransitionLog(const std::string& path, const Tree& tree, std::size_t buffer_records = 4096);
  ~TransitionLog();
  TransitionLog(const TransitionLog&) = delete;
  TransitionLog& operator=(const TransitionLog&) = delete;

  void append(std::int64_t time, std::uint32_t node, NodeStatus from, NodeStatus to,
              std::uint16_t instance = 0) {
    if (count_ == capacity_) [[unlikely]]
      flush();
    Record& r = buffer_[count_++];
    r.time = time;
    r.node = node;
    r.from = static_cast<std::uint8_t>(from);
    r.to = static_cast<std::uint8_t>(to);
    r.instance = instance;
  }
  /// The instance id of robot `robot`'s instance of ForEach node `foreach_node`, declared in
  /// the log the first time the pair is seen (a robot that rejoins keeps its id). Called when a
  /// ForEach starts an instance, never per tick. Past 65,535 pairs the id is 0xFFFF, shown as
  /// an unnamed instance.
  std::uint16_t declareInstance(std::int64_t time, std::uint32_t foreach_node,
                                std::string_view robot);
  /// Writes the buffered records and fflush()es the file.
  void flush();
  std::uint64_t recordCount() const { return written_ + count_; }

  struct Record {
    std::int64_t time;
    std::uint32_t node;
    std::uint8_t from;
    std::uint8_t to;
    std::uint16_t instance;
  };
  static_assert(sizeof(Record) == 16);
  static constexpr std::uint32_t kDeclaration = 0xFFFFFFFF;

 private:
  void writeBuffered();  ///< The buffered records into the file's stdio buffer.
  std::map<std::pair<std::uint32_t, std::string>, std::uint16_t> instances_;
  std::FILE* file_ = nullptr;
  std::unique_ptr<Record[]> buffer_;
  std::size_t count_ = 0;
  std::size_t capacity_ = 0;
  std::uint64_t written_ = 0;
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

struct TraceHost {
  std::string name;
  std::vector<std::string> paths;        ///< By node id.
  std::vector<TraceInstance> instances;  ///< By instance id - 1.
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
  /// Reads and merges log files. Throws std::runtime_error naming the file and the problem.
  static TraceSet load(const std::vector<std::string>& files);
  /// Parses one file's bytes (`name` is used in error messages).
  void add(std::string_view bytes, std::string_view name);

  const std::vector<TraceHost>& hosts() const { return hosts_; }
  /// All records, ordered by time; equal times keep file order.
  const std::vector<TraceRecord>& records() const { return records_; }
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
  std::vector<TraceHost> hosts_;
  std::vector<TraceRecord> records_;
};

}  // namespace canopy::engine

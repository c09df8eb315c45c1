#pragma once

/// The transition log: every status change of every node of one host tree, cheap enough to
/// leave on. Appending is a 16-byte store into a buffer; the buffer is written out with one
/// fwrite when full, on flush() and on destruction. Nothing is formatted while ticking.
///
/// File format, version 1, all integers little-endian:
///
///   header   "CNPYTRC1"                       8 bytes magic
///            u32 version (1)
///            u32 host name length, then the name bytes
///            u32 node count N, then N times: u32 path length, path bytes   (node ids 0..N-1)
///   records  until end of file, 16 bytes each:
///            i64 time    nanoseconds on the tree's clock (sampled once per tick)
///            u32 node    node id (pre-order index)
///            u8  from    status before (0 IDLE, 1 RUNNING, 2 SUCCESS, 3 FAILURE, 4 SKIPPED)
///            u8  to      status after
///            u16 zero
///
/// A file is one host; TraceSet::load merges several (one per host) by time.

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "canopy/runtime/status.h"
#include "canopy/runtime/value.h"

namespace canopy::runtime {

class Tree;

class TransitionLog {
 public:
  /// Creates (truncates) `path` and writes the header describing `tree`. Throws
  /// std::runtime_error if the file cannot be opened. Attach with tree.setTransitionLog(this).
  TransitionLog(const std::string& path, const Tree& tree, std::size_t buffer_records = 4096);
  ~TransitionLog();
  TransitionLog(const TransitionLog&) = delete;
  TransitionLog& operator=(const TransitionLog&) = delete;

  void append(std::int64_t time, std::uint32_t node, NodeStatus from, NodeStatus to) {
    if (count_ == capacity_) [[unlikely]]
      flush();
    Record& r = buffer_[count_++];
    r.time = time;
    r.node = node;
    r.from = static_cast<std::uint8_t>(from);
    r.to = static_cast<std::uint8_t>(to);
    r.zero = 0;
  }
  /// Writes the buffered records and fflush()es the file.
  void flush();
  std::uint64_t recordCount() const { return written_ + count_; }

  struct Record {
    std::int64_t time;
    std::uint32_t node;
    std::uint8_t from;
    std::uint8_t to;
    std::uint16_t zero;
  };
  static_assert(sizeof(Record) == 16);

 private:
  std::FILE* file_ = nullptr;
  std::unique_ptr<Record[]> buffer_;
  std::size_t count_ = 0;
  std::size_t capacity_ = 0;
  std::uint64_t written_ = 0;
};

struct TraceRecord {
  Duration time{0};
  std::uint16_t host = 0;
  std::uint32_t node = 0;
  NodeStatus from = NodeStatus::Idle;
  NodeStatus to = NodeStatus::Idle;
};

struct TraceHost {
  std::string name;
  std::vector<std::string> paths;  ///< By node id.
};

/// Which records to keep. Empty strings match everything; `node` matches a path and every
/// path below it ("root/nav" keeps "root/nav" and "root/nav/move", not "root/navx").
struct TraceFilter {
  std::string host;
  std::string node;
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
  /// Status of each node of `host` after every transition at or before `time`.
  std::vector<NodeStatus> stateAt(int host, Duration time) const;

  /// "   1.250000000  robot1  root/seq/move  RUNNING -> SUCCESS"
  std::string format(const TraceRecord& record) const;
  /// One line per node, indented by depth: "root/seq  RUNNING".
  std::string formatState(int host, Duration time) const;

 private:
  std::vector<TraceHost> hosts_;
  std::vector<TraceRecord> records_;
};

}  // namespace canopy::runtime

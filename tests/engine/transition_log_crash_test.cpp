// The transition log survives its writer: a process killed without closing the log leaves a file
// that lacks at most its last tick (none of it once the writing thread has run), and a file cut
// at any byte reads up to its last whole record, with the torn one named by its byte
// (transition_log.h, docs/traces.md "Durability").

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include "canopy/engine/transition_log.h"
#include "hand_log.h"
#include "test_support.h"

namespace canopy::engine {

using namespace canopy::format;
namespace {

using namespace std::chrono_literals;

std::string tempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          (name + "." + std::to_string(::getpid()) + ".cnpytrc"))
      .string();
}

std::vector<std::string> lines(const TraceSet& trace) {
  std::vector<std::string> out;
  for (const TraceRecord& r : trace.records()) out.push_back(trace.format(r));
  return out;
}

/// A reactive sequence of a condition and a running action: every tick logs `ok` IDLE ->
/// SUCCESS -> IDLE (the first tick also starts root and move).
struct TickedTree {
  EngineFixture f;
  std::unique_ptr<Tree> tree;
  TickedTree() {
    TreeBuilder b("robot1");
    b.reactiveSequence("root")
        .user("ok", "ScriptedCondition", {{"script", "\"S\""}})
        .user("move", "ScriptedAction", {{"script", "\"R\""}})
        .end();
    tree = f.make(b);
  }
  void tick() {
    f.clock.advance(10ms);
    tree->tickOnce();
  }
};

/// Ticks 40 times into a log at `path` with a ring of 4 records (so it also fills mid-tick);
/// with `kill` the process SIGKILLs itself instead of closing the log, at once or, with
/// `quiet_first`, once the writing thread has written the last tick without another tick.
void tickInto(const std::string& path, bool kill, bool quiet_first) {
  TickedTree t;
  auto log = std::make_unique<TransitionLog>(path, *t.tree, 4);
  const std::uintmax_t header = std::filesystem::file_size(path);
  t.tree->setTransitionLog(log.get());
  for (int i = 0; i < 40; ++i) t.tick();
  if (quiet_first) {
    // No tick comes to write the last one: the log's own thread must (a generous deadline,
    // for a loaded machine; the parent then finds the log incomplete).
    const std::uintmax_t all = header + log->recordCount() * sizeof(TransitionLog::Record);
    const auto deadline = std::chrono::steady_clock::now() + 20s;
    while (std::filesystem::file_size(path) < all && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(1ms);
    }
  }
  if (kill) ::raise(SIGKILL);
  t.tree->setTransitionLog(nullptr);
}

/// The log of tickInto(kill) run in a child process, read back.
TraceSet killedLog(const std::string& path, bool quiet_first) {
  const pid_t child = ::fork();
  if (child == 0) {
    tickInto(path, true, quiet_first);
    ::_exit(3);  // not reached
  }
  int status = 0;
  EXPECT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
  return TraceSet::load({path});
}

TEST(TransitionLogCrash, EachTicksRecordsAreInTheFileWhenTheNextTickLogs) {
  const std::string path = tempPath("per_tick");
  TickedTree t;
  TransitionLog log(path, *t.tree);
  t.tree->setTransitionLog(&log);
  t.tick();
  const auto header = std::filesystem::file_size(path);
  for (int i = 1; i < 10; ++i) {
    const std::uint64_t before = log.recordCount();
    t.tick();
    // This tick's first record wrote the ticks before it (the writing thread may have too).
    EXPECT_GE(std::filesystem::file_size(path), header + before * sizeof(TransitionLog::Record))
        << "tick " << i;
  }
  EXPECT_LE(log.writeCount(), 10u);
  t.tree->setTransitionLog(nullptr);
  std::filesystem::remove(path);
}

TEST(TransitionLogCrash, AKilledWritersLogLacksAtMostItsLastTick) {
  const std::string closed = tempPath("closed"), killed = tempPath("killed");
  tickInto(closed, false, false);
  const TraceSet a = TraceSet::load({closed});
  EXPECT_EQ(a.records().size(), 2u + 40u * 2u);
  const TraceSet b = killedLog(killed, false);
  const std::vector<std::string> all = lines(a), kept = lines(b);
  ASSERT_LE(kept.size(), all.size());
  EXPECT_GE(kept.size(), all.size() - 2) << "more than the last tick's 2 records were lost";
  EXPECT_EQ(kept, std::vector<std::string>(all.begin(), all.begin() + kept.size()));
  EXPECT_TRUE(b.warnings().empty());
  std::filesystem::remove(closed);
  std::filesystem::remove(killed);
}

TEST(TransitionLogCrash, AQuietTreesLastTickReachesTheFileWithoutAnotherTick) {
  const std::string closed = tempPath("closed_quiet"), killed = tempPath("killed_quiet");
  tickInto(closed, false, false);
  const TraceSet b = killedLog(killed, true);
  EXPECT_EQ(lines(TraceSet::load({closed})), lines(b));
  std::filesystem::remove(closed);
  std::filesystem::remove(killed);
}

TEST(TransitionLogCrash, ALogCutAtAnyByteReadsUpToItsLastWholeRecord) {
  HandLog log(3);
  const std::size_t header = log.bytes.size();
  // Where each item starts and how long it is; transitions are counted as they end.
  struct Item {
    std::size_t at;
    std::size_t bytes;
    bool transition;
  };
  std::vector<Item> items;
  const auto transition = [&](std::int64_t t, std::uint32_t node, std::uint8_t from,
                              std::uint8_t to) {
    items.push_back({log.bytes.size(), 16, true});
    log.record(t, node, from, to, 0);
  };
  transition(10, 0, 0, 1);
  transition(10, 1, 0, 1);
  // A channel declaration ("/r1/nav", one padded record) and a message (two records).
  items.push_back({log.bytes.size(), 32, false});
  log.record(20, TransitionLog::kChannelDeclaration, 7, 0, 0);
  log.bytes += std::string("/r1/nav") + std::string(9, '\0');
  items.push_back({log.bytes.size(), 32, false});
  log.record(20, TransitionLog::kMessage, 0, 0, 0);
  log.record(1, 1, 0, 0, 0);  // goal 1, node 1 (as raw bytes: goal id, node, instance)
  transition(30, 1, 1, 2);
  transition(30, 0, 1, 2);

  for (std::size_t cut = header; cut <= log.bytes.size(); ++cut) {
    TraceSet trace;
    ASSERT_NO_THROW(trace.add(std::string_view(log.bytes).substr(0, cut), "cut.trace"))
        << "cut at " << cut;
    std::size_t whole = 0;
    std::string torn;
    for (const Item& item : items) {
      if (item.at + item.bytes <= cut) {
        whole += item.transition;
      } else if (item.at < cut) {
        // Until its head is whole, an item's length is unknown: its first record is torn.
        const std::size_t known = cut - item.at < 16 ? 16 : item.bytes;
        torn = fmt::format("cut.trace: the last record, at byte {}, is torn ({} of its {} bytes)",
                           item.at, cut - item.at, known);
      }
    }
    EXPECT_EQ(trace.records().size(), whole) << "cut at " << cut;
    EXPECT_EQ(trace.warnings(),
              torn.empty() ? std::vector<std::string>{} : std::vector<std::string>{torn})
        << "cut at " << cut;
  }
}

}  // namespace
}  // namespace canopy::engine

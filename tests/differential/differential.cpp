#include "differential.h"

#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "canopy/compiler/compilation.h"
#include "canopy/compiler/lower/bundle_writer.h"
#include "canopy/engine/blackboard.h"
#include "canopy/engine/clock.h"
#include "canopy/engine/registry.h"
#include "canopy/engine/remote_channel.h"
#include "canopy/engine/testing/scripted_nodes.h"
#include "canopy/engine/transition_log.h"
#include "canopy/engine/tree.h"
#include "canopy/format/tree_format.h"
#include "canopy/transport/in_process.h"

namespace canopy::differential {

namespace format = canopy::format;
namespace engine = canopy::engine;

std::string NodeEvent::text() const {
  std::string s;
  for (const std::string& l : identity) s += (s.empty() ? "" : "/") + l;
  return s + ":" + what;
}

namespace {

std::vector<format::TreeSpec> compile(const std::string& source, const std::string& manifest_path,
                                      const std::string* dir) {
  CompileOptions options;
  options.node_manifests.push_back(manifest_path);
  Compilation c(options);
  c.parseText("generated.task", source);
  c.check();
  const split::SplitProgram* program = c.split();
  if (!program || c.diags().hasErrors() || !c.ioError().empty()) {
    std::ostringstream out;
    c.diags().printText(out, {});
    throw std::runtime_error("the compiler rejected the program:\n" + c.ioError() + out.str());
  }
  lower::Bundle bundle = lower::buildBundle(c, *program);
  if (!bundle.problems.empty()) {
    throw std::runtime_error("the backend could not lower the program:\n" +
                             lower::describeProblems(bundle, c.sources()));
  }
  if (dir) {
    const std::string error = lower::writeBundle(bundle, *dir);
    if (!error.empty()) throw std::runtime_error(error);
  }
  std::vector<format::TreeSpec> trees;
  for (const split::Host& h : program->hosts) {
    auto file = bundle.files.find("hosts/" + h.name + ".tree");
    if (file != bundle.files.end()) trees.push_back(format::readTree(file->second));
  }
  if (trees.empty() || trees[0].host != program->hosts[0].name) {
    throw std::runtime_error("the bundle has no planner tree");
  }
  return trees;
}

}  // namespace

std::vector<format::TreeSpec> compileToTrees(const std::string& source,
                                             const std::string& manifest_path) {
  return compile(source, manifest_path, nullptr);
}

std::vector<format::TreeSpec> writeSplitBundle(const std::string& source,
                                               const std::string& manifest_path,
                                               const std::string& dir) {
  return compile(source, manifest_path, &dir);
}

std::vector<std::vector<std::vector<std::string>>> identities(
    const std::vector<format::TreeSpec>& trees) {
  using Path = std::vector<std::string>;
  std::vector<std::vector<Path>> out(trees.size());
  std::map<std::string, Path> client_prefix;  // channel name -> path above the client
  for (std::size_t t = 0; t < trees.size(); ++t) {
    const format::TreeSpec& spec = trees[t];
    out[t].resize(spec.nodes.size());
    std::vector<std::pair<std::uint32_t, Path>> open;  // (end, path) of the ancestors
    for (std::uint32_t i = 0; i < spec.nodes.size(); ++i) {
      const format::NodeSpec& n = spec.nodes[i];
      while (!open.empty() && open.back().first <= i) open.pop_back();
      Path path = open.empty() ? Path{} : open.back().second;
      if (n.kind == format::NodeKind::ActionClient) {
        client_prefix[spec.channels.at(static_cast<std::size_t>(n.channel)).name] = path;
      } else if (n.kind == format::NodeKind::ServerRoot) {
        auto c = client_prefix.find(spec.channels.at(static_cast<std::size_t>(n.channel)).name);
        if (c == client_prefix.end()) throw std::runtime_error("a server without a client");
        path = c->second;
      } else if (!n.doc().empty()) {
        path.push_back(n.doc());
        out[t][i] = path;
      }
      open.emplace_back(n.end, std::move(path));
    }
  }
  return out;
}

namespace {

/// Turns one tree's ticks and halts into NodeEvents of its labelled nodes.
class Recorder final : public engine::ExecutionObserver {
 public:
  Recorder(std::vector<std::vector<std::string>> ids, std::vector<NodeEvent>& log)
      : ids_(std::move(ids)), running_(ids_.size(), false), log_(log) {}
  /// Called before each tick of the tree.
  void beginTick() { tick_start_ = log_.size(); }
  void onTicked(std::uint32_t node, format::NodeStatus result) override {
    if (ids_[node].empty()) return;
    if (!running_[node]) {
      // The node started this tick: before everything its descendants did in the tick (the
      // observer hears of a node only when it returns).
      const std::vector<std::string>& id = ids_[node];
      std::size_t at = log_.size();
      while (at > tick_start_ && below(log_[at - 1].identity, id)) --at;
      log_.insert(log_.begin() + static_cast<std::ptrdiff_t>(at), NodeEvent{id, 'B'});
    }
    running_[node] = result == format::NodeStatus::Running;
    if (!running_[node]) log_.push_back({ids_[node], format::statusLetter(result)});
  }
  void onHalted(std::uint32_t node) override {
    if (ids_[node].empty()) return;
    running_[node] = false;
    log_.push_back({ids_[node], 'H'});
  }

 private:
  static bool below(const std::vector<std::string>& node, const std::vector<std::string>& of) {
    return node.size() > of.size() && std::equal(of.begin(), of.end(), node.begin());
  }
  std::vector<std::vector<std::string>> ids_;
  std::vector<bool> running_;
  std::size_t tick_start_ = 0;
  std::vector<NodeEvent>& log_;
};

/// A run of a concurrent `parallel all`: its start, one class of events for the children
/// without a cut (their order is kept) and one per child with a cut, then its end.
struct Block;
struct Item {
  std::string event;
  std::unique_ptr<Block> block;
};
struct Block {
  std::string start, end;
  bool closed = false;
  std::vector<std::vector<Item>> classes;
};

/// An event placed next to a run of a concurrent parallel that has not ended happened during
/// that run without being under it, so it depends on the run's end: mark it, so that no other
/// order of the same events can give the same canonical form.
std::string placed(const std::vector<Item>& where, std::string event) {
  for (const Item& it : where) {
    if (it.block && !it.block->closed) return "!" + event + " (during an unfinished parallel)";
  }
  return event;
}

void flatten(const std::vector<Item>& items, std::vector<std::string>& out) {
  for (const Item& it : items) {
    if (!it.block) {
      out.push_back(it.event);
      continue;
    }
    out.push_back(it.block->start);
    for (const std::vector<Item>& c : it.block->classes) flatten(c, out);
    if (!it.block->end.empty()) out.push_back(it.block->end);
  }
}

}  // namespace

std::vector<std::string> canonical(const std::vector<NodeEvent>& events,
                                   const std::map<std::string, LabelInfo>& labels) {
  std::vector<Item> top;
  std::map<std::vector<std::string>, Block*> open;  // identity of the parallel -> its run
  for (const NodeEvent& e : events) {
    // The innermost open run above the node, and the class of the child it is under.
    std::vector<Item>* where = &top;
    for (std::size_t len = e.identity.size(); len-- > 1;) {
      const std::vector<std::string> prefix(e.identity.begin(),
                                            e.identity.begin() + static_cast<std::ptrdiff_t>(len));
      auto b = open.find(prefix);
      if (b == open.end()) continue;
      const LabelInfo& p = labels.at(prefix.back());
      const auto child = std::find(p.children.begin(), p.children.end(), e.identity[len]);
      const auto index = static_cast<std::size_t>(child - p.children.begin());
      where =
          &b->second
               ->classes[child == p.children.end() || !p.remote_children[index] ? 0 : index + 1];
      break;
    }
    auto label = labels.find(e.identity.back());
    const bool concurrent = label != labels.end() && label->second.concurrent;
    if (concurrent && e.what == 'B') {
      auto block = std::make_unique<Block>();
      block->start = e.text();
      block->classes.resize(label->second.children.size() + 1);
      block->start = placed(*where, block->start);
      open[e.identity] = block.get();
      where->push_back({{}, std::move(block)});
      continue;
    }
    if (concurrent && open.count(e.identity)) {
      open[e.identity]->end = e.text();
      open[e.identity]->closed = true;
      open.erase(e.identity);
      continue;
    }
    where->push_back({placed(*where, e.text()), nullptr});
  }
  std::vector<std::string> out;
  flatten(top, out);
  return out;
}

std::vector<NodeEvent> eventsFromLogs(const std::vector<std::string>& log_files,
                                      const std::vector<format::TreeSpec>& trees,
                                      MergeOrder* order) {
  const engine::TraceSet trace = engine::TraceSet::load(log_files);
  if (order) {
    order->matched += trace.matchedMessages();
    order->stamped_before_send += trace.receiptsBeforeTheirSend();
  }
  const auto ids = identities(trees);
  // Log host index -> tree index.
  std::vector<std::size_t> tree(trace.hosts().size(), trees.size());
  for (std::size_t h = 0; h < trace.hosts().size(); ++h) {
    for (std::size_t t = 0; t < trees.size(); ++t) {
      if (trees[t].host == trace.hosts()[h].name) tree[h] = t;
    }
    if (tree[h] == trees.size()) {
      throw std::runtime_error("a log of host " + trace.hosts()[h].name + " the bundle lacks");
    }
  }
  struct Stamped {
    NodeEvent event;
    std::size_t seq;  ///< The record's place in the merged trace.
  };
  std::vector<Stamped> out;
  auto below = [](const std::vector<std::string>& node, const std::vector<std::string>& of) {
    return node.size() > of.size() && std::equal(of.begin(), of.end(), node.begin());
  };
  // Where each host's current tick may have begun in the merged trace: right after the host's
  // previous record (a tick: one host's records of one time). Another host's records may lie
  // inside it: a tick that sends a goal can take in the reply before it ends, and its first
  // item is then the goal it sent, which is not a transition.
  std::vector<std::size_t> tick_start(trace.hosts().size(), 0);
  std::vector<std::size_t> after_last(trace.hosts().size(), 0);
  std::vector<std::int64_t> tick_time(trace.hosts().size(),
                                      std::numeric_limits<std::int64_t>::min());
  using S = format::NodeStatus;
  const std::vector<engine::TraceRecord>& records = trace.records();
  for (std::size_t k = 0; k < records.size(); ++k) {
    const engine::TraceRecord& r = records[k];
    if (r.time.count() != tick_time[r.host]) {
      tick_time[r.host] = r.time.count();
      tick_start[r.host] = after_last[r.host];
    }
    after_last[r.host] = k + 1;
    const std::vector<std::string>& id = ids[tree[r.host]].at(r.node);
    if (id.empty()) continue;
    const bool finished = r.to == S::Success || r.to == S::Failure || r.to == S::Skipped;
    if (r.from != S::Running && r.to != S::Idle) {
      // Started in this tick: before what its descendants did in the same tick, on this host
      // or, through a goal it sent, on another (a node's status is logged when it returns).
      std::size_t at = out.size();
      while (at > 0 && out[at - 1].seq >= tick_start[r.host] &&
             below(out[at - 1].event.identity, id)) {
        --at;
      }
      out.insert(out.begin() + static_cast<std::ptrdiff_t>(at), {{id, 'B'}, k});
    }
    if (finished) out.push_back({{id, format::statusLetter(r.to)}, k});
    if (r.from == S::Running && r.to == S::Idle) out.push_back({{id, 'H'}, k});
  }
  std::vector<NodeEvent> events;
  for (Stamped& s : out) events.push_back(std::move(s.event));
  return events;
}

format::NodeStatus runLogged(const format::TreeSpec& spec, const std::string& log_file,
                             std::int64_t max_ticks) {
  engine::NodeRegistry registry;
  engine::testing::registerScriptedNodes(registry);
  engine::MockClock clock;
  engine::TreeOptions options;
  options.registry = &registry;
  options.clock = &clock;
  options.on_diagnostic = [](const engine::RuntimeDiagnostic&) {};
  engine::Tree tree(spec, std::move(options));
  engine::TransitionLog log(log_file, tree);
  tree.setTransitionLog(&log);
  for (std::int64_t i = 0; i < max_ticks; ++i) {
    clock.set(format::Duration{i * spec.tick_period.count()});
    const format::NodeStatus s = tree.tickOnce();
    if (s != format::NodeStatus::Running) return s;
  }
  return format::NodeStatus::Running;
}

RunResult runHosts(const std::vector<format::TreeSpec>& trees, bool robots_first,
                   std::int64_t max_planner_ticks) {
  RunResult result;
  engine::NodeRegistry registry;
  engine::testing::registerScriptedNodes(registry);
  engine::MockClock clock;
  std::map<std::string, std::unique_ptr<transport::InProcessActionChannel>> channels;
  engine::ChannelDirectory directory;
  for (const format::TreeSpec& t : trees) {
    for (const format::ChannelSpec& ch : t.channels) {
      auto& c = channels[ch.name];
      if (!c) {
        c = std::make_unique<transport::InProcessActionChannel>(ch.name);
        directory.addClient(ch.name, c->client());
        directory.addServer(ch.name, c->server());
      }
    }
  }
  const auto ids = identities(trees);
  std::vector<std::unique_ptr<Recorder>> recorders;
  std::vector<std::unique_ptr<engine::Tree>> hosts;
  for (std::size_t t = 0; t < trees.size(); ++t) {
    engine::TreeOptions options;
    options.registry = &registry;
    options.clock = &clock;
    options.channels = &directory;
    options.on_diagnostic = [&result, host = trees[t].host](const engine::RuntimeDiagnostic& d) {
      result.diagnostics.push_back(host + " " + d.path + ": " + d.message);
    };
    hosts.push_back(std::make_unique<engine::Tree>(trees[t], std::move(options)));
    recorders.push_back(std::make_unique<Recorder>(ids[t], result.events));
    hosts.back()->setObserver(recorders.back().get());
  }
  // Each host ticks at multiples of its own period; at equal times the planner goes first
  // (or last, with robots_first), then the robots in fleet order.
  std::vector<std::int64_t> next(hosts.size(), 0);
  std::vector<std::size_t> order(hosts.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  if (robots_first) std::rotate(order.begin(), order.begin() + 1, order.end());
  std::int64_t stop = -1;  // after the planner finished: let robots run two more periods
  std::int64_t longest = 0;
  for (const format::TreeSpec& t : trees)
    longest = std::max<std::int64_t>(longest, t.tick_period.count());
  auto variables = [&] {
    const format::BlackboardSpec& bb = trees[0].blackboard;
    for (std::size_t s = 0; s < bb.slots.size(); ++s) {
      const std::string& name = bb.slots[s].name;
      if (name.size() < 2 || (name[0] != 'v' && name[0] != 'w') ||
          name.find_first_not_of("0123456789", 1) != std::string::npos) {
        continue;
      }
      const format::Value v = hosts[0]->blackboard().value(static_cast<std::int32_t>(s));
      if (const auto* i = v.get<std::int64_t>()) result.variables[name] = *i;
      if (const auto* a = v.get<std::vector<std::int64_t>>()) {
        result.variables["len(" + name + ")"] = static_cast<std::int64_t>(a->size());
        for (std::size_t k = 0; k < a->size(); ++k) {
          result.variables[fmt::format("{}[{}]", name, k)] = (*a)[k];
        }
      }
    }
  };
  for (;;) {
    const std::int64_t now = *std::min_element(next.begin(), next.end());
    if (stop >= 0 && now > stop) break;
    clock.set(format::Duration{now});
    for (std::size_t h : order) {
      if (next[h] != now) continue;
      if (h == 0 && stop >= 0) {
        next[h] = std::numeric_limits<std::int64_t>::max();
        continue;
      }
      recorders[h]->beginTick();
      const format::NodeStatus s = hosts[h]->tickOnce();
      next[h] += trees[h].tick_period.count();
      if (h == 0) {
        ++result.planner_ticks;
        if (s != format::NodeStatus::Running) {
          result.root = s;
          result.finished = true;
          result.end_ns = now;
          stop = now + 2 * longest;
        } else if (result.planner_ticks >= max_planner_ticks) {
          result.root = s;
          result.end_ns = now;
          variables();
          return result;
        }
      }
    }
  }
  variables();
  return result;
}

namespace {

std::string joined(const std::vector<std::string>& lines, std::size_t mark) {
  std::string out;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    out += fmt::format("  {}{:>4} {}\n", i == mark ? ">>" : "  ", i, lines[i]);
  }
  return out;
}

std::vector<std::string> texts(const std::vector<NodeEvent>& events) {
  std::vector<std::string> out;
  for (const NodeEvent& e : events) out.push_back(e.text());
  return out;
}

}  // namespace

CaseOutcome checkProgram(const GeneratedProgram& program, const std::string& manifest_path,
                         bool verbose, bool compare_variables) {
  CaseOutcome outcome;
  auto fail = [&](const std::string& what) {
    outcome.ok = false;
    outcome.report += fmt::format(
        "seed {}: {}\nrerun: canopy_differential --seed {} --verbose\n--- split program\n{}",
        program.seed, what, program.seed, program.split_source);
  };
  std::vector<format::TreeSpec> unsplit_trees, split_trees;
  try {
    unsplit_trees = compileToTrees(program.unsplit_source, manifest_path);
  } catch (const std::exception& e) {
    fail(fmt::format("the unsplit program does not compile: {}\n--- unsplit program\n{}", e.what(),
                     program.unsplit_source));
    return outcome;
  }
  try {
    split_trees = compileToTrees(program.split_source, manifest_path);
  } catch (const std::exception& e) {
    fail(fmt::format("the split program does not compile: {}", e.what()));
    return outcome;
  }
  if (unsplit_trees.size() != 1) {
    fail("the unsplit program has robot trees");
    return outcome;
  }
  constexpr std::int64_t kMaxTicks = 5000;
  const RunResult reference = runHosts({unsplit_trees[0]}, false, kMaxTicks);
  if (!reference.finished) {
    outcome.skipped = true;
    return outcome;
  }
  const bool robots_first = (program.seed & 1) != 0;
  // A split run may need more planner ticks: every remote result arrives at least a tick later.
  const RunResult split = runHosts(split_trees, robots_first, 20 * reference.planner_ticks + 200);

  const std::vector<std::string> want = canonical(reference.events, program.labels);
  const std::vector<std::string> got = canonical(split.events, program.labels);
  std::string problem;
  if (!split.finished) {
    problem = fmt::format("the split planner did not finish in {} ticks (the unsplit one took {})",
                          split.planner_ticks, reference.planner_ticks);
  } else if (split.root != reference.root) {
    problem = fmt::format("root status {} split, {} unsplit", format::toString(split.root),
                          format::toString(reference.root));
  } else if (want != got) {
    std::size_t i = 0;
    while (i < want.size() && i < got.size() && want[i] == got[i]) ++i;
    problem = fmt::format("the event sequences differ at event {}", i);
  } else if (split.diagnostics.size() != reference.diagnostics.size()) {
    problem = "the runtime diagnostics differ";
  } else if (compare_variables && split.variables != reference.variables) {
    problem = "the planner variables end with different values:";
    for (const auto& [name, value] : reference.variables) {
      auto it = split.variables.find(name);
      if (it == split.variables.end() || it->second != value) {
        problem += fmt::format(
            " {} = {} unsplit, {} split", name, value,
            it == split.variables.end() ? std::string("(absent)") : std::to_string(it->second));
      }
    }
  }
  if (problem.empty() && !verbose) return outcome;
  std::size_t mark = 0;
  while (mark < want.size() && mark < got.size() && want[mark] == got[mark]) ++mark;
  std::string detail = fmt::format(
      "--- unsplit: {} after {} planner ticks; canonical events\n{}"
      "--- split: {} after {} planner ticks ({} ms); canonical events\n{}"
      "--- split events as they happened\n{}",
      format::toString(reference.root), reference.planner_ticks, joined(want, mark),
      format::toString(split.root), split.planner_ticks, split.end_ns / 1'000'000,
      joined(got, mark), joined(texts(split.events), static_cast<std::size_t>(-1)));
  for (const std::string& d : reference.diagnostics) detail += "  unsplit diagnostic: " + d + "\n";
  for (const std::string& d : split.diagnostics) detail += "  split diagnostic: " + d + "\n";
  for (const format::TreeSpec& t : split_trees)
    detail += "--- " + t.host + "\n" + format::writeTree(t);
  if (!problem.empty()) {
    fail(problem);
    outcome.report += detail;
  } else {
    outcome.report =
        fmt::format("seed {}: equivalent\n{}{}", program.seed, program.split_source, detail);
  }
  return outcome;
}

}  // namespace canopy::differential

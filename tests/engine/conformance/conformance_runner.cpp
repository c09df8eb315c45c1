// Runs conformance cases: a tree (NAME.tree, in the text tree format) ticked on a mock clock,
// compared tick by tick with the expected trace NAME.trace.
//
// Trace format:
//   # comment lines (kept by --update)
//   nodes PATH PATH ...          one column per node; every node of the tree must appear
//   TICK TIME CELL CELL ...      one row per tick: the tick number (1, 2, ...), the mock clock
//                                time set before the tick (0ms, 150ms, ...), then per node what
//                                happened during the tick, in order: R S F K for each status it
//                                returned, H when it was halted while RUNNING, "-" for nothing.
//                                A retry ticking a failing child three times shows "FFF".
//
// A case may instead be a `.task` program (NAME.task): it is compiled through the real front
// end and backend, its scripted leaves declared by the node manifest of engine/testing (as
// `canopy check --nodes` would read it), and the planner's lowered tree is run. A node with a
// doc comment (`/// move`) takes the comment as its name, so the trace can name nodes as the
// `.tree` case does: NAME.task is checked against NAME.task.trace if it exists, else against
// NAME.trace, the same expected run as NAME.tree.
//
// Usage: canopy_conformance [--update] CASE.tree|CASE.task...   (--update rewrites the traces;
//        never in CI)
//        canopy_conformance --write-manifest FILE   the scripted nodes' manifest, for
//        `canopy check --nodes FILE CASE.task`

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "canopy/compiler/compilation.h"
#include "canopy/compiler/lower/bundle_writer.h"
#include "canopy/engine/registry.h"
#include "canopy/engine/testing/scripted_nodes.h"
#include "canopy/engine/tree.h"
#include "canopy/format/duration.h"
#include "canopy/format/tree_format.h"

namespace format = canopy::format;
namespace engine = canopy::engine;

namespace {

struct Row {
  int tick = 0;
  std::string time;
  std::vector<std::string> cells;
};

struct Trace {
  std::vector<std::string> comments;
  std::vector<std::string> columns;
  std::vector<Row> rows;
};

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(fmt::format("cannot open {}", path));
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> split(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> out;
  for (std::string word; in >> word;) out.push_back(word);
  return out;
}

Trace parseTrace(const std::string& text, const std::string& name) {
  Trace t;
  std::istringstream in(text);
  int number = 0;
  for (std::string line; std::getline(in, line);) {
    ++number;
    const std::vector<std::string> words = split(line);
    if (words.empty()) continue;
    if (words[0].starts_with('#')) {
      t.comments.push_back(line);
      continue;
    }
    if (words[0] == "nodes") {
      t.columns.assign(words.begin() + 1, words.end());
      continue;
    }
    if (t.columns.empty()) {
      throw std::runtime_error(
          fmt::format("{}:{}: the \"nodes\" line must come first", name, number));
    }
    if (words.size() != t.columns.size() + 2) {
      throw std::runtime_error(fmt::format("{}:{}: {} cells for {} nodes", name, number,
                                           words.size() < 2 ? 0 : words.size() - 2,
                                           t.columns.size()));
    }
    Row row;
    row.tick = std::stoi(words[0]);
    row.time = words[1];
    row.cells.assign(words.begin() + 2, words.end());
    t.rows.push_back(std::move(row));
  }
  return t;
}

std::string formatTrace(const Trace& t) {
  std::vector<std::size_t> width(t.columns.size() + 2, 0);
  width[0] = 4;
  width[1] = 5;
  for (std::size_t c = 0; c < t.columns.size(); ++c) width[c + 2] = t.columns[c].size();
  for (const Row& r : t.rows) {
    width[0] = std::max(width[0], std::to_string(r.tick).size());
    width[1] = std::max(width[1], r.time.size());
    for (std::size_t c = 0; c < r.cells.size(); ++c)
      width[c + 2] = std::max(width[c + 2], r.cells[c].size());
  }
  std::string out;
  for (const std::string& c : t.comments) out += c + "\n";
  out += fmt::format("{:<{}} ", "nodes", width[0] + width[1] + 1);
  for (std::size_t c = 0; c < t.columns.size(); ++c) {
    out += fmt::format("{:<{}}", t.columns[c], c + 1 < t.columns.size() ? width[c + 2] + 2 : 0);
  }
  out += "\n";
  for (const Row& r : t.rows) {
    std::string line = fmt::format("{:<{}} {:<{}} ", r.tick, width[0], r.time, width[1]);
    for (std::size_t c = 0; c < r.cells.size(); ++c) {
      line += fmt::format("{:<{}}", r.cells[c], width[c + 2] + 2);
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    out += line + "\n";
  }
  return out;
}

/// Records, per node, the letters of one tick.
class EventRecorder final : public engine::ExecutionObserver {
 public:
  explicit EventRecorder(std::size_t nodes) : events_(nodes), halts_(nodes, 0) {}
  void onTicked(std::uint32_t node, format::NodeStatus result) override {
    events_[node] += format::statusLetter(result);
  }
  void onHalted(std::uint32_t node) override {
    events_[node] += 'H';
    ++halts_[node];
  }
  std::string take(std::uint32_t node) {
    std::string e = std::move(events_[node]);
    events_[node].clear();
    return e.empty() ? "-" : e;
  }
  std::int64_t halts(std::uint32_t node) const { return halts_[node]; }

 private:
  std::vector<std::string> events_;
  std::vector<std::int64_t> halts_;
};

format::Duration parseTime(const std::string& text, const std::string& where) {
  const format::DurationParse parsed = format::parseDuration(text);
  if (!parsed) throw std::runtime_error(fmt::format("{}: {}", where, parsed.error));
  return *parsed.value;
}

/// The planner's tree of a `.task` case, its nodes named by their doc comments.
format::TreeSpec compileCase(const std::string& task_path, const std::string& manifest_path) {
  canopy::CompileOptions options;
  options.node_manifests.push_back(manifest_path);
  canopy::Compilation c(options);
  if (!c.parseFile(task_path)) throw std::runtime_error(c.ioError());
  c.check();
  const canopy::split::SplitProgram* program = c.split();
  if (!program || c.diags().hasErrors() || !c.ioError().empty()) {
    std::ostringstream out;
    c.diags().printText(out, {});
    throw std::runtime_error("the program does not compile:\n" + c.ioError() + out.str());
  }
  const canopy::lower::Bundle bundle = canopy::lower::buildBundle(c, *program);
  if (!bundle.problems.empty()) {
    throw std::runtime_error(canopy::lower::describeProblems(bundle, c.sources()));
  }
  const std::string planner = program->hosts.at(0).name;
  format::TreeSpec spec = format::readTree(bundle.files.at("hosts/" + planner + ".tree"));
  for (format::NodeSpec& n : spec.nodes) {
    if (!n.doc().empty()) n.name = n.doc();
  }
  format::validateTree(spec);  // doc names must be unique among siblings, like node names
  return spec;
}

/// Runs one case; returns true when it matches (or was updated).
bool runCase(const std::string& case_path, bool update, const std::string& manifest_path) {
  const bool task = case_path.ends_with(".task");
  const std::string base = case_path.substr(0, case_path.size() - std::string(".tree").size());
  std::string trace_path = base + ".trace";
  if (task && (update || std::ifstream(case_path + ".trace"))) trace_path = case_path + ".trace";
  const std::string name = base.substr(base.find_last_of('/') + 1) + (task ? " (.task)" : "");
  const std::string& tree_path = case_path;

  engine::NodeRegistry registry;
  engine::testing::registerScriptedNodes(registry);
  engine::MockClock clock;
  engine::TreeOptions options;
  options.registry = &registry;
  options.clock = &clock;
  std::vector<std::string> diagnostics;
  options.on_diagnostic = [&](const engine::RuntimeDiagnostic& d) {
    diagnostics.push_back(d.path + ": " + d.message);
  };
  engine::Tree tree(
      task ? compileCase(case_path, manifest_path) : format::readTree(readFile(case_path)),
      std::move(options));

  std::ifstream probe(trace_path);
  if (!probe && !update) {
    fmt::print("FAIL {}: {} is missing; run canopy_conformance --update {} to create it\n", name,
               trace_path, tree_path);
    return false;
  }
  Trace expected;
  if (probe) expected = parseTrace(readFile(trace_path), trace_path);
  if (expected.columns.empty()) {
    for (std::uint32_t i = 0; i < tree.size(); ++i) expected.columns.push_back(tree.path(i));
  }

  std::vector<std::uint32_t> column_node;
  std::vector<bool> covered(tree.size(), false);
  for (const std::string& path : expected.columns) {
    const std::int32_t node = tree.find(path);
    if (node < 0) {
      fmt::print("FAIL {}: the trace names node '{}', which the tree does not have\n", name, path);
      return false;
    }
    column_node.push_back(static_cast<std::uint32_t>(node));
    covered[static_cast<std::size_t>(node)] = true;
  }
  for (std::uint32_t i = 0; i < tree.size(); ++i) {
    if (!covered[i]) {
      fmt::print("FAIL {}: node '{}' has no column in the trace\n", name, tree.path(i));
      return false;
    }
  }

  EventRecorder recorder(tree.size());
  tree.setObserver(&recorder);
  Trace actual = expected;
  actual.rows.clear();
  bool ok = true;
  std::string report;
  for (std::size_t r = 0; r < expected.rows.size(); ++r) {
    const Row& want = expected.rows[r];
    const std::string where = fmt::format("{} tick {}", trace_path, want.tick);
    if (want.tick != static_cast<int>(r) + 1) {
      throw std::runtime_error(fmt::format("{}: ticks must be numbered 1, 2, 3, ...", where));
    }
    clock.set(parseTime(want.time, where));
    tree.tickOnce();
    Row got{want.tick, want.time, {}};
    for (std::uint32_t node : column_node) got.cells.push_back(recorder.take(node));
    if (got.cells != want.cells) {
      ok = false;
      std::string expected_line = fmt::format("  {:>4} {:>6}  expected", want.tick, want.time);
      std::string actual_line = fmt::format("  {:>4} {:>6}  actual  ", "", "");
      std::string marks = fmt::format("  {:>4} {:>6}          ", "", "");
      for (std::size_t c = 0; c < got.cells.size(); ++c) {
        const std::size_t w =
            std::max({expected.columns[c].size(), want.cells[c].size(), got.cells[c].size()});
        expected_line += fmt::format("  {:<{}}", want.cells[c], w);
        actual_line += fmt::format("  {:<{}}", got.cells[c], w);
        marks +=
            fmt::format("  {:<{}}", want.cells[c] == got.cells[c] ? "" : std::string(w, '^'), w);
      }
      report += expected_line + "\n" + actual_line + "\n" + marks + "\n";
    }
    actual.rows.push_back(std::move(got));
  }

  // The halt hooks of the scripted leaves must have run exactly once per H.
  for (std::uint32_t i = 0; i < tree.size(); ++i) {
    if (const auto* c = engine::testing::scriptCounters(tree, i);
        c && c->halts != recorder.halts(i)) {
      ok = false;
      report += fmt::format("  {}: halt hook ran {} times, the engine halted it {} times\n",
                            tree.path(i), c->halts, recorder.halts(i));
    }
  }

  if (update) {
    if (actual.rows.empty()) {
      fmt::print("FAIL {}: {} has no rows to fill in; add \"1 0ms\" style rows first\n", name,
                 trace_path);
      return false;
    }
    std::ofstream(trace_path, std::ios::binary) << formatTrace(actual);
    fmt::print("updated {}\n", trace_path);
    return true;
  }
  if (ok) {
    fmt::print("ok   {} ({} ticks)\n", name, expected.rows.size());
    return true;
  }
  std::string header = fmt::format("  {:>4} {:>6}          ", "tick", "time");
  for (std::size_t c = 0; c < expected.columns.size(); ++c) {
    const std::size_t w = std::max(expected.columns[c].size(), std::size_t{1});
    header += fmt::format("  {:<{}}", expected.columns[c], w);
  }
  fmt::print("FAIL {} ({} vs {})\n{}\n{}", name, tree_path, trace_path, header, report);
  for (const std::string& d : diagnostics) fmt::print("  diagnostic: {}\n", d);
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  bool update = false;
  std::vector<std::string> cases;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--update") {
      update = true;
    } else if (arg == "--write-manifest" && i + 1 < argc) {
      // The scripted nodes' manifest, for `canopy check --nodes FILE CASE.task`.
      std::ofstream(argv[++i]) << engine::testing::scriptedNodesManifest();
      return 0;
    } else if (arg.ends_with(".tree") || arg.ends_with(".task")) {
      cases.push_back(arg);
    } else {
      std::cerr << "usage: canopy_conformance [--update] CASE.tree|CASE.task...\n";
      return 2;
    }
  }
  if (cases.empty()) {
    std::cerr << "usage: canopy_conformance [--update] CASE.tree|CASE.task...\n";
    return 2;
  }
  const std::filesystem::path manifest =
      std::filesystem::temp_directory_path() /
      fmt::format("canopy_conformance_nodes_{}.json", ::getpid());
  std::ofstream(manifest) << engine::testing::scriptedNodesManifest();
  int failures = 0;
  for (const std::string& c : cases) {
    try {
      if (!runCase(c, update, manifest.string())) ++failures;
    } catch (const std::exception& e) {
      fmt::print("FAIL {}: {}\n", c, e.what());
      ++failures;
    }
  }
  std::filesystem::remove(manifest);
  return failures == 0 ? 0 : 1;
}

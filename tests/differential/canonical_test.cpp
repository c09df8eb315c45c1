// canonical(): exactly the reorderings split equivalence allows, no more (docs/semantics.md).

#include <gtest/gtest.h>

#include "differential.h"

namespace canopy::differential {
namespace {

/// P = n1, a concurrent `parallel all` with children n2 (a cut below it), n3 (none), n4 (cut).
std::map<std::string, LabelInfo> labels() {
  std::map<std::string, LabelInfo> l;
  l["n1"] = {"parallel all", true, {"n2", "n3", "n4"}, {true, false, true}};
  l["n2"] = {"r1.ScriptedAction", false, {}, {}};
  l["n3"] = {"ScriptedAction", false, {}, {}};
  l["n4"] = {"r2.ScriptedAction", false, {}, {}};
  l["n0"] = {"sequence", false, {"n1", "n5"}, {true, false}};
  l["n5"] = {"ScriptedAction", false, {}, {}};
  return l;
}

NodeEvent ev(const std::string& path, char what) {
  NodeEvent e;
  for (std::size_t at = 0; at <= path.size();) {
    std::size_t slash = std::min(path.find('/', at), path.size());
    e.identity.push_back(path.substr(at, slash - at));
    at = slash + 1;
  }
  e.what = what;
  return e;
}

std::vector<NodeEvent> run(const std::vector<std::pair<std::string, char>>& events) {
  std::vector<NodeEvent> out;
  for (const auto& [p, w] : events) out.push_back(ev(p, w));
  return out;
}

TEST(Canonical, BranchesOfAConcurrentParallelCommute) {
  const auto a = run({{"n0", 'B'},
                      {"n0/n1", 'B'},
                      {"n0/n1/n2", 'B'},
                      {"n0/n1/n3", 'B'},
                      {"n0/n1/n4", 'B'},
                      {"n0/n1/n3", 'S'},
                      {"n0/n1/n2", 'S'},
                      {"n0/n1/n4", 'F'},
                      {"n0/n1", 'F'},
                      {"n0", 'F'}});
  const auto b = run({{"n0", 'B'},
                      {"n0/n1", 'B'},
                      {"n0/n1/n3", 'B'},
                      {"n0/n1/n3", 'S'},
                      {"n0/n1/n4", 'B'},
                      {"n0/n1/n4", 'F'},
                      {"n0/n1/n2", 'B'},
                      {"n0/n1/n2", 'S'},
                      {"n0/n1", 'F'},
                      {"n0", 'F'}});
  EXPECT_EQ(canonical(a, labels()), canonical(b, labels()));
}

TEST(Canonical, OneBranchKeepsItsOrder) {
  const auto a = run({{"n0/n1", 'B'}, {"n0/n1/n2", 'B'}, {"n0/n1/n2", 'S'}, {"n0/n1", 'S'}});
  const auto b = run({{"n0/n1", 'B'}, {"n0/n1/n2", 'S'}, {"n0/n1/n2", 'B'}, {"n0/n1", 'S'}});
  EXPECT_NE(canonical(a, labels()), canonical(b, labels()));
}

TEST(Canonical, NothingLeavesTheRunOfTheParallel) {
  // n5 runs after the parallel: it may not move into it.
  const auto a =
      run({{"n0/n1", 'B'}, {"n0/n1/n2", 'B'}, {"n0/n1/n2", 'S'}, {"n0/n1", 'S'}, {"n0/n5", 'B'}});
  const auto b =
      run({{"n0/n1", 'B'}, {"n0/n1/n2", 'B'}, {"n0/n5", 'B'}, {"n0/n1/n2", 'S'}, {"n0/n1", 'S'}});
  EXPECT_NE(canonical(a, labels()), canonical(b, labels()));
}

TEST(Canonical, TwoRunsOfTheParallelStayApart) {
  const auto a = run({{"n0/n1", 'B'},
                      {"n0/n1/n2", 'S'},
                      {"n0/n1", 'S'},
                      {"n0/n1", 'B'},
                      {"n0/n1/n4", 'S'},
                      {"n0/n1", 'S'}});
  const auto b = run({{"n0/n1", 'B'},
                      {"n0/n1/n4", 'S'},
                      {"n0/n1", 'S'},
                      {"n0/n1", 'B'},
                      {"n0/n1/n2", 'S'},
                      {"n0/n1", 'S'}});
  EXPECT_NE(canonical(a, labels()), canonical(b, labels()));
}

TEST(Canonical, ChildrenWithoutACutKeepTheirOrderAgainstEachOther) {
  std::map<std::string, LabelInfo> l = labels();
  l["n1"].remote_children = {true, false, false};
  const auto a = run({{"n0/n1", 'B'}, {"n0/n1/n3", 'S'}, {"n0/n1/n4", 'S'}, {"n0/n1", 'S'}});
  const auto b = run({{"n0/n1", 'B'}, {"n0/n1/n4", 'S'}, {"n0/n1/n3", 'S'}, {"n0/n1", 'S'}});
  EXPECT_NE(canonical(a, l), canonical(b, l));
}

TEST(Canonical, WithoutAConcurrentParallelTheOrderIsTheSequence) {
  std::map<std::string, LabelInfo> l = labels();
  l["n1"].concurrent = false;
  const auto a = run({{"n0/n1", 'B'}, {"n0/n1/n2", 'S'}, {"n0/n1/n4", 'S'}, {"n0/n1", 'S'}});
  const auto b = run({{"n0/n1", 'B'}, {"n0/n1/n4", 'S'}, {"n0/n1/n2", 'S'}, {"n0/n1", 'S'}});
  EXPECT_NE(canonical(a, l), canonical(b, l));
  EXPECT_EQ(canonical(a, l).size(), 4u);
}

}  // namespace
}  // namespace canopy::differential

#include "canopy/format/tree_format.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "test_support.h"

namespace canopy::engine {

using namespace canopy::format;
namespace {

using namespace std::chrono_literals;

TreeSpec sampleSpec() {
  TreeBuilder b("robot1");
  b.tickPeriod(50ms)
      .slot("battery", 0.5)
      .slot("docked", false)
      .slot("i", std::int64_t{0})
      .slot("goals", Value(std::vector<Pose2D>{{1, 2, 0}, {3.5, -4, 1.25}}))
      .slot("names", ValueType{BaseType::String, true})
      .slot("label", std::string("say \"hi\"\n"))
      .slot("wait", Duration{1500us})
      .opaqueSlot("path", "Path")
      .parameter("robot", std::string("r1"))
      .channel("/robot1/nav", ChannelRole::Client, {"goals"}, {"battery"});
  b.sequence("root")
      .doc("Patrol; then rest.")
      .condition("low", "load battery; push.f 0.2; lt.f; and.jump +3; load docked; not")
      .script("next", "load i; push.i 1; add.i; len goals; mod.i; store i")
      .parallel("both", -1, 1)
      .user("move", "ScriptedAction", {{"script", "\"RS\""}})
      .actionClient("go", "/robot1/nav")
      .end()
      .timeout("limit", 2s)
      .delay("later", 10ms)
      .sleep("nap", 1us)
      .runOnce("once", false)
      .alwaysSuccess("ok")
      .end();
  TreeSpec spec = b.build();
  spec.expressions[0].source = "battery < 0.2 && !docked";
  return spec;
}

TEST(TreeFormat, RoundTripsByteForByte) {
  const TreeSpec spec = sampleSpec();
  const std::string text = writeTree(spec);
  const TreeSpec back = readTree(text);
  EXPECT_EQ(writeTree(back), text);
  EXPECT_TRUE(back == spec);
  EXPECT_EQ(back.nodes.size(), spec.nodes.size());
  EXPECT_EQ(back.expressions, spec.expressions);
  EXPECT_EQ(back.channels, spec.channels);
  for (std::size_t i = 0; i < spec.nodes.size(); ++i) {
    EXPECT_EQ(back.nodes[i].end, spec.nodes[i].end) << i;
    EXPECT_EQ(back.nodes[i].ports(), spec.nodes[i].ports()) << i;
    EXPECT_EQ(back.nodes[i].duration, spec.nodes[i].duration) << i;
  }
  for (std::size_t i = 0; i < spec.blackboard.slots.size(); ++i) {
    EXPECT_EQ(back.blackboard.slots[i].initial, spec.blackboard.slots[i].initial) << i;
  }
}

TEST(TreeFormat, WritesTheDocumentedLayout) {
  const std::string text = writeTree(sampleSpec());
  EXPECT_TRUE(
      text.starts_with("canopy-tree 2\nhost robot1\nperiod 50ms\nslot battery float = 0.5\n"))
      << text;
  EXPECT_NE(
      text.find("\n  Condition low {load battery; push.f 0.2; lt.f; and.jump +3; load docked; "
                "not} source=\"battery < 0.2 && !docked\"\n"),
      std::string::npos)
      << text;
  EXPECT_NE(text.find("\n    UserNode move type=ScriptedAction .script=\"RS\"\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("slot goals pose[] = [(1.0, 2.0, 0.0), (3.5, -4.0, 1.25)]"),
            std::string::npos);
  EXPECT_NE(text.find("slot names string[]\n"), std::string::npos);
  EXPECT_NE(text.find("slot wait duration = 1500us\n"), std::string::npos);
  EXPECT_NE(text.find("Parallel both success=-1 failure=1\n"), std::string::npos);
}

void expectError(std::string_view text, int line, std::string_view fragment) {
  try {
    readTree(text);
    FAIL() << "expected an error for:\n" << text;
  } catch (const TreeFormatError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(TreeFormat, NodeOriginsNameASourceLineAndColumn) {
  TreeSpec spec = sampleSpec();
  spec.sources = {"std/nav.task", "patrol.task"};
  spec.origins.resize(spec.nodes.size());
  spec.origins[0] = {1, 12, 3};
  spec.origins[1] = {0, 7, 1};
  const std::string text = writeTree(spec);
  EXPECT_NE(text.find("period 50ms\nsource 1 \"std/nav.task\"\nsource 2 \"patrol.task\"\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find(" at=2:12:3\n"), std::string::npos) << text;
  EXPECT_NE(text.find(" at=1:7:1\n"), std::string::npos) << text;
  // A node without a position has no at=, and reads back without one.
  const TreeSpec back = readTree(text);
  EXPECT_EQ(back.sources, spec.sources);
  EXPECT_EQ(back.origins, spec.origins);
  EXPECT_EQ(writeTree(back), text);
  // A file without sources has no origins; a version 1 file has neither.
  EXPECT_TRUE(readTree(writeTree(sampleSpec())).origins.empty());
  std::string v1 = writeTree(sampleSpec());
  v1.replace(0, 13, "canopy-tree 1");
  EXPECT_EQ(readTree(v1), sampleSpec());
}

TEST(TreeFormat, BadOriginsAreErrorsOnTheirLine) {
  const std::string head = "canopy-tree 2\nsource 1 \"a.task\"\ntree\nSequence root\n";
  expectError(head + "  AlwaysSuccess a at=1:0:3\n", 5, "FILE:LINE:COLUMN, each from 1");
  expectError(head + "  AlwaysSuccess a at=1:2\n", 5, "FILE:LINE:COLUMN");
  expectError(head + "  AlwaysSuccess a at=1:2:3x\n", 5, "FILE:LINE:COLUMN");
  expectError(head + "  AlwaysSuccess a at=2:2:3\n", 5, "names source 2, and 1 are declared");
  expectError("canopy-tree 2\nsource 2 \"a.task\"\ntree\nAlwaysSuccess a\n", 2,
              "numbered from 1 in order");
  expectError("canopy-tree 1\nsource 1 \"a.task\"\ntree\nAlwaysSuccess a\n", 2,
              "unknown declaration 'source'");
  expectError("canopy-tree 1\ntree\nAlwaysSuccess a at=1:1:1\n", 3, "no parameter 'at'");
  // Origins come with their files, one per node.
  TreeSpec spec = sampleSpec();
  spec.origins.resize(2);
  EXPECT_THROW(validateTree(spec), SpecError);
  spec.sources = {"a.task"};
  spec.origins.resize(spec.nodes.size());
  spec.origins[3] = {1, 4, 1};
  EXPECT_THROW(validateTree(spec), SpecError);
  spec.origins[3] = {0, 4, 1};
  EXPECT_NO_THROW(validateTree(spec));
}

TEST(TreeFormat, ErrorsNameTheLineAndTheProblem) {
  expectError("canopy-tree 3\n", 1, "first line");
  expectError("canopy-tree 1\nhost h\ntree\nSequense root\n", 4, "unknown node kind 'Sequense'");
  expectError("canopy-tree 1\ntree\nSequence root\n    AlwaysSuccess a\n", 4, "indented deeper");
  expectError("canopy-tree 1\nslot x float = true\ntree\nAlwaysSuccess a\n", 2, "");
  expectError("canopy-tree 1\ntree\nRepeat r cycles=x\n  AlwaysSuccess a\n", 3, "cycles");
  expectError("canopy-tree 1\ntree\nSequence root\n  Condition c {load nope}\n", 4,
              "no slot named 'nope'");
  expectError("canopy-tree 1\ntree\nSequence root\n  IfThenElse i\n    AlwaysSuccess a\n", 4,
              "children");
  expectError(
      "canopy-tree 1\nslot b bool\ntree\nSequence root\n  Condition c {load b; "
      "push.i 1}\n",
      5, "condition must leave one bool");
  // Found by the tree fuzzer (tests/fuzz/tree_fuzzer.cpp): a duration where a pose wants a
  // number, a duration past 64 bits of nanoseconds, and a type or ports on a kind that reads
  // neither (the writer would drop them).
  expectError("canopy-tree 1\nslot p pose = (0.0, 0.0, 0ns)\ntree\nAlwaysSuccess a\n", 2,
              "'0ns' is not a number");
  expectError("canopy-tree 1\nslot d duration = 9999999999999min\ntree\nAlwaysSuccess a\n", 2,
              "out of range");
  expectError("canopy-tree 1\ntree\nInverter root type=ScriptedAction\n  AlwaysSuccess a\n", 3,
              "takes no type");
  expectError("canopy-tree 1\ntree\nSequence root .script=\"S\"\n  AlwaysSuccess a\n", 3,
              "takes no port bindings");
  // A control character in a word would not survive writing the tree back (a trailing \r
  // is taken for a CRLF line end).
  expectError("canopy-tree 1\ntree\nSequence root\n  UserNode b type=Act\f\r\r\n", 4, "type 'Act");
  expectError("canopy-tree 1\nslot x\a int\ntree\nAlwaysSuccess a\n", 2, "control characters");
}

// Sibling names are checked in the same pass as the rest: one name set per depth, reused by
// every parent at that depth, so a name may recur under another parent but not under one.
TEST(TreeFormat, SiblingNamesAreUniqueUnderEachParent) {
  const std::string ok =
      "canopy-tree 1\ntree\nSequence root\n  Sequence a\n    AlwaysSuccess x\n"
      "    AlwaysSuccess y\n  Sequence b\n    AlwaysSuccess x\n    Sequence y\n"
      "      AlwaysSuccess x\n      AlwaysSuccess a\n    AlwaysSuccess z\n";
  EXPECT_NO_THROW(readTree(ok));
  // The second `x` under `b`, after a deeper parent at the next depth was opened and closed.
  expectError(ok + "    AlwaysSuccess x\n", 7, "node 4 'b' (Sequence) has two children named 'x'");
  expectError("canopy-tree 1\ntree\nFallback root\n  AlwaysSuccess a\n  AlwaysFailure a\n", 3,
              "two children named 'a'");
}

// The fields few nodes have live out of line; a node still copies and compares like plain data.
TEST(TreeFormat, NodeDetailsCopyAndCompareByValue) {
  const TreeSpec spec = sampleSpec();
  const auto user = std::find_if(spec.nodes.begin(), spec.nodes.end(),
                                 [](const NodeSpec& n) { return n.kind == NodeKind::UserNode; });
  ASSERT_NE(user, spec.nodes.end());
  ASSERT_FALSE(user->ports().empty());
  NodeSpec copy = *user;
  EXPECT_EQ(copy, *user);
  copy.mutableDetails().ports.clear();
  EXPECT_NE(copy, *user) << "the copy's details are its own";
  EXPECT_FALSE(user->ports().empty());
  NodeSpec plain;
  NodeSpec emptied;
  emptied.mutableDetails().doc = "";
  EXPECT_EQ(plain, emptied) << "absent details read as empty ones";
  EXPECT_TRUE(plain.doc().empty() && plain.userType().empty() && plain.ports().empty());
}

// readTree seals what it validated so Tree does not check it again; the seal must not let a
// spec changed afterwards, or a spec built by hand, skip the checks.
TEST(TreeFormat, TreeChecksASpecChangedAfterReadingOrBuiltByHand) {
  EngineFixture f;
  const std::string text =
      "canopy-tree 1\nslot b bool\nslot x float\ntree\nSequence root\n"
      "  Condition c {load b}\n  Script s {push.f 1.0; store x}\n";
  const TreeSpec read = readTree(text);
  EXPECT_TRUE(read.seal.covers(read));
  EXPECT_NO_THROW(f.make(read));
  const TreeSpec copy = read;
  EXPECT_TRUE(copy.seal.covers(copy)) << "a copy is the same spec";
  EXPECT_EQ(copy, read);
  // The seal's fingerprint is taken in the checking pass; covers() takes it in a pass of its
  // own. Both must read the same fields: ports, parameters, channels, every instruction.
  const TreeSpec built = sampleSpec();
  EXPECT_TRUE(built.seal.covers(built));
  const TreeSpec reread = readTree(writeTree(built));
  EXPECT_TRUE(reread.seal.covers(reread));

  TreeSpec wrong_type = read;  // `load b` now claims to load a pose from a bool slot
  wrong_type.expressions[0].code[0].op = Op::LoadPose;
  EXPECT_FALSE(wrong_type.seal.covers(wrong_type));
  EXPECT_THROW(f.make(wrong_type), LoadError);

  TreeSpec bad_slot = read;
  bad_slot.expressions[1].code[1].arg = 7;
  EXPECT_THROW(f.make(bad_slot), LoadError);

  TreeSpec bad_nesting = read;
  bad_nesting.nodes[1].end = 3;  // the condition would contain the script
  EXPECT_THROW(f.make(bad_nesting), LoadError);

  TreeSpec by_hand;  // never read or built: no seal, checked in full
  by_hand.nodes = read.nodes;
  by_hand.blackboard = read.blackboard;
  by_hand.expressions = read.expressions;
  by_hand.expressions[0].code[0].op = Op::LoadInt;
  EXPECT_FALSE(by_hand.seal.covers(by_hand));
  EXPECT_THROW(f.make(by_hand), LoadError);
  by_hand.seal = read.seal;  // a seal taken from another spec does not cover this one
  EXPECT_FALSE(by_hand.seal.covers(by_hand));
  EXPECT_THROW(f.make(by_hand), LoadError);
}

TEST(TreeFormat, ParsesATenThousandNodeTreeQuickly) {
  TreeBuilder b("big");
  b.sequence("root");
  for (int i = 0; i < 100; ++i) {
    b.fallback(std::string("f").append(std::to_string(i)));
    for (int j = 0; j < 99; ++j) b.alwaysFailure(std::string("leaf").append(std::to_string(j)));
    b.end();
  }
  b.end();
  const std::string text = writeTree(b.build());
  const TreeSpec spec = readTree(text);
  EXPECT_EQ(spec.nodes.size(), 10001u);
  EXPECT_EQ(writeTree(spec), text);
}

}  // namespace
}  // namespace canopy::engine

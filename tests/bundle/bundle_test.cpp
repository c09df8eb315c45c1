// The bundle end to end: every example and split golden case compiles to a bundle whose hosts
// load, instantiate and tick; bundles round-trip and are deterministic; corrupted bundles are
// rejected with an error naming the file and the problem.

#include "canopy/format/bundle.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "canopy/compiler/lower/bundle_writer.h"
#include "canopy/compiler/sema/sema.h"
#include "canopy/engine/clock.h"
#include "canopy/engine/registry.h"
#include "canopy/engine/remote_channel.h"
#include "canopy/engine/robot_directory.h"
#include "canopy/engine/tree.h"
#include "canopy/format/tree_format.h"
#include "canopy/transport/in_process.h"

namespace canopy {
namespace {

namespace fs = std::filesystem;
using namespace canopy::format;
using namespace canopy::engine;

/// Programs that use what this version cannot lower, and the reason reported.
std::string unsupportedReason(const std::string&) {
  return {};
}
bool isUnsupported(const std::string& name) {
  return !unsupportedReason(name).empty();
}

std::vector<fs::path> programs() {
  std::vector<fs::path> out;
  const fs::path root = CANOPY_SOURCE_DIR;
  for (const auto& dir : fs::directory_iterator(root / "examples")) {
    for (const auto& f : fs::directory_iterator(dir.path())) {
      if (f.path().extension() == ".task") out.push_back(f.path());
    }
  }
  for (const auto& f : fs::directory_iterator(root / "tests/compiler/golden/split")) {
    if (f.path().extension() == ".task") out.push_back(f.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

struct Compiled {
  std::unique_ptr<Compilation> compilation;
  lower::Bundle bundle;
};

Compiled compile(const fs::path& path) {
  Compiled c{std::make_unique<Compilation>(), {}};
  EXPECT_TRUE(c.compilation->parseFile(path.string()));
  c.compilation->check();
  const split::SplitProgram* program = c.compilation->split();
  EXPECT_TRUE(program) << path;
  if (program) c.bundle = lower::buildBundle(*c.compilation, *program);
  return c;
}

/// A fresh folder of this process: ctest runs each test as its own process, in parallel, so
/// two tests asking for the same name must not share it.
fs::path tempDir(const std::string& name) {
  fs::path dir =
      fs::temp_directory_path() / ("canopy_bundle_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

std::string readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Test doubles for every action and condition the program declares (std.nav's among them),
/// with the declared ports: actions run one tick then succeed, conditions are false.
class DoubleAction final : public StatefulActionNode {
 public:
  explicit DoubleAction(const NodeContext&) {}
  NodeStatus onStart() override { return NodeStatus::Running; }
  NodeStatus onRunning() override { return NodeStatus::Success; }
  void onHalted() override {}
};
class DoubleCondition final : public ConditionNode {
 public:
  explicit DoubleCondition(const NodeContext&) {}
  bool check() override { return false; }
};

/// The doubles' ports are read off the tree (a slot's type, or a constant's), so the registry
/// accepts exactly the bindings the compiler made; the role comes from the declaration.
void registerDoubles(const Program& program, const TreeSpec& tree, NodeRegistry& registry) {
  for (const NodeSpec& n : tree.nodes) {
    if (n.kind != NodeKind::UserNode || registry.find(n.userType())) continue;
    auto symbol = program.globals.find(n.userType());
    ASSERT_NE(symbol, program.globals.end()) << n.userType();
    NodeTypeInfo info;
    info.name = n.userType();
    info.role =
        symbol->second->kind == SymbolKind::Condition ? NodeRole::Condition : NodeRole::Action;
    info.stateful = info.role == NodeRole::Action;
    for (const format::PortBinding& b : n.ports()) {
      PortInfo port;
      port.name = b.port;
      if (b.slot >= 0) {
        const SlotSpec& slot = tree.blackboard.slots[static_cast<std::size_t>(b.slot)];
        port.direction = PortDirection::InOut;
        port.type = slot.type;
        port.opaque_type = slot.opaque_type;
      } else {
        port.type = *b.constant.type();
      }
      info.ports.push_back(std::move(port));
    }
    if (info.role == NodeRole::Condition) {
      info.factory = [](const NodeContext& ctx) { return std::make_unique<DoubleCondition>(ctx); };
    } else {
      info.factory = [](const NodeContext& ctx) { return std::make_unique<DoubleAction>(ctx); };
    }
    registry.add(std::move(info));
  }
}

/// simdjson's reason after the manifest reader's "not valid JSON" prefix, or empty when the
/// message is another.
std::string notJsonBecause(const std::string& message) {
  const std::string prefix = "manifest.json: not valid JSON (truncated or corrupted?): ";
  if (message.rfind(prefix, 0) != 0) return "";
  return message.substr(prefix.size());
}

std::string writeAndLoadError(const fs::path& dir, const std::string& host) {
  try {
    loadBundle(dir, host);
  } catch (const BundleError& e) {
    return e.what();
  }
  return "loaded";
}

class EveryProgram : public ::testing::TestWithParam<fs::path> {};

TEST_P(EveryProgram, CompilesLoadsAndTicks) {
  const fs::path path = GetParam();
  const std::string name = path.stem().string();
  Compiled c = compile(path);
  if (isUnsupported(name)) {
    ASSERT_FALSE(c.bundle.problems.empty());
    EXPECT_NE(std::string(c.bundle.problems[0].what()).find(unsupportedReason(name)),
              std::string::npos)
        << c.bundle.problems[0].what();
    EXPECT_TRUE(c.bundle.files.empty());
    return;
  }
  ASSERT_TRUE(c.bundle.problems.empty())
      << lower::describeProblems(c.bundle, c.compilation->sources());
  const fs::path dir = tempDir(name);
  ASSERT_EQ(lower::writeBundle(c.bundle, dir.string()), "");

  const BundleManifest manifest = loadManifest(dir);
  EXPECT_EQ(writeManifest(manifest), readAll(dir / "manifest.json")) << "manifest round trip";
  std::vector<std::unique_ptr<transport::InProcessActionChannel>> channels;
  ChannelDirectory directory;
  for (const BundleChannel& ch : manifest.channels) {
    channels.push_back(std::make_unique<transport::InProcessActionChannel>());
    directory.addClient(ch.name, channels.back()->client());
    directory.addServer(ch.name, channels.back()->server());
  }
  // Robots of open types join as `<type>_1`; the planner's ForEach reaches them in process.
  transport::InProcessFleet fleet;
  std::vector<std::pair<std::string, LoadedBundle>> trees;
  for (const BundleHost& h : manifest.hosts) {
    if (h.tree.empty()) continue;
    trees.emplace_back(h.name, loadBundle(dir, h.name));
    EXPECT_EQ(writeTree(trees.back().second.tree), readAll(dir / h.tree))
        << h.tree << " round trip";
  }
  for (const BundleRobotType& t : manifest.robot_types) {
    if (t.tree.empty()) continue;
    EXPECT_TRUE(t.open) << t.name;
    const std::string text = readAll(dir / t.tree);
    EXPECT_EQ(writeTree(readTree(text)), text) << t.tree << " round trip";
    const std::string robot = t.name + "_1";
    trees.emplace_back(robot, loadBundleForRobot(dir, t.name, robot));
    EXPECT_EQ(trees.back().second.tree.host, robot);
    for (const ChannelSpec& ch : trees.back().second.tree.channels) {
      EXPECT_TRUE(ch.name.starts_with("/" + robot + "/")) << ch.name;
      directory.addServer(ch.name, fleet.channel(ch.name).server());
    }
    fleet.join(t.name, robot);
  }
  for (auto& [host, b] : trees) {
    NodeRegistry registry;
    registerDoubles(*c.compilation->program(), b.tree, registry);
    MockClock clock;
    TreeOptions options;
    options.registry = &registry;
    options.clock = &clock;
    options.channels = &directory;
    options.robots = &fleet.directory();
    options.channel_factory = &fleet;
    options.on_diagnostic = [&, host = host](const RuntimeDiagnostic& d) {
      ADD_FAILURE() << host << " " << d.path << ": " << d.message;
    };
    Tree tree(b.tree, options);
    for (int i = 0; i < 5; ++i) {
      tree.tickOnce();
      clock.advance(b.tree.tick_period);
    }
    EXPECT_EQ(tree.tickCount(), 5u);
  }
  EXPECT_GT(trees.size(), 0u);
}

INSTANTIATE_TEST_SUITE_P(Bundle, EveryProgram, ::testing::ValuesIn(programs()),
                         [](const auto& param) {
                           std::string n = param.param.parent_path().filename().string() + "_" +
                                           param.param.stem().string();
                           for (char& ch : n) {
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           }
                           return n;
                         });

TEST(Bundle, CompilingTwiceGivesTheSameBytes) {
  for (const fs::path& p : programs()) {
    if (isUnsupported(p.stem().string())) continue;
    EXPECT_EQ(compile(p).bundle.files, compile(p).bundle.files) << p;
  }
}

TEST(Bundle, PatrolHasTheExpectedLayout) {
  Compiled c = compile(fs::path(CANOPY_SOURCE_DIR) / "examples/patrol/patrol.task");
  std::vector<std::string> files;
  for (const auto& [f, text] : c.bundle.files) files.push_back(f);
  EXPECT_EQ(files,
            (std::vector<std::string>{"hosts/r1.tree", "hosts/r2.tree", "hosts/r3.tree",
                                      "hosts/tpu.tree", "manifest.json", "sources/1-core.task",
                                      "sources/2-patrol.task", "sources/3-nav.task"}));
  const BundleManifest m = readManifest(c.bundle.files.at("manifest.json"));
  // The copies of the sources are the texts the manifest's hashes name.
  for (std::size_t i = 0; i < m.sources.size(); ++i) {
    EXPECT_EQ(sha256Hex(c.bundle.files.at(bundleSourceFile(i, m.sources[i].path))),
              m.sources[i].sha256)
        << m.sources[i].path;
  }
  // Every node of the planner's tree points at the statement it was lowered from.
  const TreeSpec tpu = readTree(c.bundle.files.at("hosts/tpu.tree"));
  ASSERT_EQ(tpu.sources, std::vector<std::string>{"patrol.task"});
  ASSERT_EQ(tpu.origins.size(), tpu.nodes.size());
  const std::string& text = c.bundle.files.at("sources/2-patrol.task");
  const auto line_of = [&](std::uint32_t node) {
    std::size_t at = 0;
    for (std::uint32_t l = 1; l < tpu.origins[node].line; ++l) at = text.find('\n', at) + 1;
    return text.substr(at + tpu.origins[node].column - 1,
                       text.find('\n', at) - at - (tpu.origins[node].column - 1));
  };
  for (std::uint32_t i = 0; i < tpu.nodes.size(); ++i) {
    EXPECT_GT(tpu.origins[i].line, 0u) << tpu.nodes[i].name;
    if (tpu.nodes[i].kind == NodeKind::ActionClient) {
      EXPECT_TRUE(line_of(i).starts_with("r.Navigate(")) << line_of(i);
    }
    if (tpu.nodes[i].kind == NodeKind::Repeat) {
      EXPECT_TRUE(line_of(i).starts_with("repeat")) << line_of(i);
    }
  }
  ASSERT_EQ(m.channels.size(), 3u);
  EXPECT_EQ(m.channels[0].command_topic, "/r1/navigate/command");
  EXPECT_EQ(m.channels[0].client, "tpu");
  EXPECT_EQ(m.channels[0].server, "r1");
  ASSERT_EQ(m.channels[0].command.size(), 1u);
  EXPECT_EQ(m.channels[0].command[0].type, (ValueType{BaseType::Pose2D, false}));
  EXPECT_EQ(m.channels[0].qos.liveliness_lease, std::chrono::seconds(2));
  ASSERT_EQ(m.hosts.size(), 4u);
  EXPECT_EQ(m.hosts[1].tick_period, std::chrono::milliseconds(50));
  EXPECT_EQ(m.hosts[0].tick_period, std::chrono::milliseconds(100));
  ASSERT_EQ(m.robot_types.size(), 1u);
  EXPECT_EQ(m.robot_types[0].recovery, "Recover");
  auto source = std::find_if(m.sources.begin(), m.sources.end(),
                             [&](const BundleSource& s) { return s.path == "patrol.task"; });
  ASSERT_NE(source, m.sources.end());
  EXPECT_EQ(m.sources.size(), 3u);  // std.core, std.nav and the program
  EXPECT_EQ(source->sha256,
            sha256Hex(readAll(fs::path(CANOPY_SOURCE_DIR) / "examples/patrol/patrol.task")));
}

TEST(Bundle, Sha256MatchesTheStandardVectors) {
  EXPECT_EQ(sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256Hex(std::string(1000, 'a')),
            "41edece42d63e8d9bf515a9ba6932e1c20cbc9f5a5d134645adb5db1b9737ea3");
  // 56 bytes: the length no longer fits in the last block; 112: two blocks of message, then
  // a block of padding alone; a million bytes: many blocks in one call.
  EXPECT_EQ(sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(sha256Hex("abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmno"
                      "ijklmnopjklmnopqklmnopqrlmnopqrsmnopqrstnopqrstu"),
            "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1");
  EXPECT_EQ(sha256Hex(std::string(1'000'000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

/// Compiles `path` (as given) with the working directory set to `cwd`.
std::map<std::string, std::string> compileFrom(const fs::path& cwd, const fs::path& path) {
  const fs::path before = fs::current_path();
  fs::current_path(cwd);
  Compiled c = compile(path);
  fs::current_path(before);
  EXPECT_TRUE(c.bundle.problems.empty());
  return c.bundle.files;
}

TEST(Bundle, SourcePathsAreRelativeToTheRootFileSoBytesDoNotDependOnTheWorkingDirectory) {
  const fs::path root = CANOPY_SOURCE_DIR;
  const auto from_root = compileFrom(root, "examples/fleet-join/fleet-join.task");
  const auto from_example = compileFrom(root / "examples/fleet-join", "fleet-join.task");
  const auto from_tests = compileFrom(root / "tests", "../examples/fleet-join/fleet-join.task");
  const auto absolute =
      compileFrom(fs::temp_directory_path(), root / "examples/fleet-join/fleet-join.task");
  EXPECT_EQ(from_root, from_example);
  EXPECT_EQ(from_root, from_tests);
  EXPECT_EQ(from_root, absolute);
  const BundleManifest m = readManifest(from_root.at("manifest.json"));
  std::vector<std::string> paths;
  for (const BundleSource& s : m.sources) paths.push_back(s.path);
  EXPECT_EQ(paths, (std::vector<std::string>{"std/core.task", "fleet-join.task", "std/nav.task"}));
}

TEST(Bundle, ImportsAreRecordedRelativeToTheRootFile) {
  const fs::path dir = tempDir("imports");
  fs::create_directories(dir / "app");
  fs::create_directories(dir / "lib");
  std::ofstream(dir / "lib/shared.task") << "action Beep2();\n";
  std::ofstream(dir / "app/main.task")
      << "import \"../lib/shared.task\";\nfleet { planner tpu; }\ntree main() { Beep2(); }\n";
  const auto a = compileFrom(dir, "app/main.task");
  const auto b = compileFrom(dir / "app", "main.task");
  EXPECT_EQ(a, b);
  const BundleManifest m = readManifest(a.at("manifest.json"));
  std::vector<std::string> paths;
  for (const BundleSource& s : m.sources) paths.push_back(s.path);
  EXPECT_EQ(paths, (std::vector<std::string>{"std/core.task", "main.task", "../lib/shared.task"}));
}

/// The bundle of examples/fleet-join, byte for byte (tests/bundle/golden/fleet-join/; rewrite
/// with CANOPY_UPDATE_GOLDEN=1 and review the diff).
TEST(Bundle, FleetJoinMatchesItsGoldenFiles) {
  Compiled c = compile(fs::path(CANOPY_SOURCE_DIR) / "examples/fleet-join/fleet-join.task");
  ASSERT_TRUE(c.bundle.problems.empty())
      << lower::describeProblems(c.bundle, c.compilation->sources());
  const fs::path golden = fs::path(CANOPY_SOURCE_DIR) / "tests/bundle/golden/fleet-join";
  const char* update = std::getenv("CANOPY_UPDATE_GOLDEN");
  if (update && std::string(update) == "1") {
    ASSERT_EQ(lower::writeBundle(c.bundle, golden.string()), "");
  }
  std::vector<std::string> files;
  for (const auto& [file, text] : c.bundle.files) {
    files.push_back(file);
    EXPECT_EQ(text, readAll(golden / file)) << file;
  }
  EXPECT_EQ(files, (std::vector<std::string>{"hosts/tpu.tree", "manifest.json",
                                             "sources/1-core.task", "sources/2-fleet-join.task",
                                             "sources/3-nav.task", "types/Turtle.tree"}));
  const BundleManifest m = readManifest(c.bundle.files.at("manifest.json"));
  ASSERT_EQ(m.channels.size(), 1u);
  EXPECT_EQ(m.channels[0].name, "~/go_to");
  EXPECT_EQ(m.channels[0].client, "tpu");
  EXPECT_EQ(m.channels[0].server, "each_Turtle");
  ASSERT_EQ(m.robot_types.size(), 1u);
  EXPECT_TRUE(m.robot_types[0].open);
  EXPECT_EQ(m.robot_types[0].tree, "types/Turtle.tree");
}

/// The fleet-join bundle running: the planner from hosts/tpu.tree, robots that join from
/// types/Turtle.tree, all in one process. Each joining robot gets its own shuttle, which sends
/// it the stations in turn; a robot that leaves stops being sent goals.
TEST(Bundle, FleetJoinRunsWithRobotsJoiningAndLeaving) {
  Compiled c = compile(fs::path(CANOPY_SOURCE_DIR) / "examples/fleet-join/fleet-join.task");
  const fs::path dir = tempDir("fleet_join_run");
  ASSERT_EQ(lower::writeBundle(c.bundle, dir.string()), "");
  transport::InProcessFleet fleet;
  MockClock clock;
  NodeRegistry registry;
  LoadedBundle planner = loadBundle(dir, "tpu");
  registerDoubles(*c.compilation->program(), planner.tree, registry);
  TreeOptions po;
  po.registry = &registry;
  po.clock = &clock;
  po.robots = &fleet.directory();
  po.channel_factory = &fleet;
  Tree tpu(planner.tree, po);

  struct Robot {
    LoadedBundle bundle;
    ChannelDirectory channels;
    std::unique_ptr<Tree> tree;
  };
  std::map<std::string, Robot> robots;
  auto start = [&](const std::string& name) {
    Robot& r = robots[name];
    r.bundle = loadBundleForRobot(dir, "Turtle", name);
    registerDoubles(*c.compilation->program(), r.bundle.tree, registry);
    for (const ChannelSpec& ch : r.bundle.tree.channels)
      r.channels.addServer(ch.name, fleet.channel(ch.name).server());
    TreeOptions o;
    o.registry = &registry;
    o.clock = &clock;
    o.channels = &r.channels;
    r.tree = std::make_unique<Tree>(r.bundle.tree, o);
    fleet.join("Turtle", name);
  };
  auto goal_of = [&](const std::string& name) {
    Robot& r = robots.at(name);
    return r.tree->blackboard().value(r.bundle.tree.blackboard.find("a1.goal"));
  };
  auto round = [&] {
    EXPECT_EQ(tpu.tickOnce(), NodeStatus::Running);
    for (auto& [name, r] : robots) r.tree->tickOnce();
    clock.advance(std::chrono::milliseconds(50));
  };
  const std::int32_t each = tpu.find("ForEach");
  ASSERT_EQ(each, 0);
  round();
  EXPECT_TRUE(tpu.instanceRobots(0).empty());
  start("t7");
  std::vector<Value> goals;
  for (int i = 0; i < 12; ++i) {
    round();
    if (goals.empty() || !(goals.back() == goal_of("t7"))) goals.push_back(goal_of("t7"));
  }
  // The shuttle alternates between the two stations.
  ASSERT_GE(goals.size(), 3u);
  EXPECT_EQ(goals[0], Value(Pose2D{0.0, 0.0, 0.0}));
  EXPECT_EQ(goals[1], Value(Pose2D{4.0, 0.0, 3.14}));
  EXPECT_EQ(goals[2], Value(Pose2D{0.0, 0.0, 0.0}));
  start("t8");
  round();
  EXPECT_EQ(tpu.instanceRobots(0), (std::vector<std::string>{"t7", "t8"}));
  fleet.leave("Turtle", "t7");
  round();
  EXPECT_EQ(tpu.instanceRobots(0), std::vector<std::string>{"t8"});
  const std::int32_t server = robots.at("t7").tree->find("go_to");
  ASSERT_GE(server, 0);
  robots.at("t7").tree->tickOnce();
  EXPECT_EQ(robots.at("t7").tree->status(0), NodeStatus::Running);  // idle server: waits
  EXPECT_EQ(robots.at("t7").tree->status(1), NodeStatus::Idle) << "its goal was cancelled";
}

TEST(Bundle, AnOpaqueVariableUsedOnOneRobotLivesThereAcrossTwoCuts) {
  const fs::path dir = tempDir("opaque");
  fs::create_directories(dir);
  std::ofstream(dir / "p.task") << R"(import std.nav;
fleet { planner tpu; robot type Turtle; robot r1: Turtle; }
var plan: Path;
tree main() {
  r1.ComputePathToPose(goal = Pose2D(1.0, 0.0, 0.0), path -> plan);
  Wait(1s);
  r1.FollowPath(path = plan);
}
)";
  Compiled c = compile(dir / "p.task");
  ASSERT_TRUE(c.bundle.problems.empty())
      << lower::describeProblems(c.bundle, c.compilation->sources());
  const TreeSpec r1 = readTree(c.bundle.files.at("hosts/r1.tree"));
  const std::int32_t plan = r1.blackboard.find("plan");
  ASSERT_GE(plan, 0);
  EXPECT_EQ(r1.blackboard.slots[static_cast<std::size_t>(plan)].opaque_type, "Path");
  int bound = 0;
  for (const NodeSpec& n : r1.nodes) {
    for (const format::PortBinding& b : n.ports()) bound += b.port == "path" && b.slot == plan;
  }
  EXPECT_EQ(bound, 2) << "both calls share the robot's slot";
  const BundleManifest m = readManifest(c.bundle.files.at("manifest.json"));
  ASSERT_EQ(m.channels.size(), 2u);
  for (const BundleChannel& ch : m.channels) {
    for (const BundleField& f : ch.command) EXPECT_NE(f.type.base, BaseType::Opaque) << f.name;
    for (const BundleField& f : ch.state) EXPECT_NE(f.type.base, BaseType::Opaque) << f.name;
  }
  EXPECT_EQ(readTree(c.bundle.files.at("hosts/tpu.tree")).blackboard.find("plan"), -1);
}

TEST(Bundle, AnInputParameterIsTheArgumentsValueAtTheCall) {
  const fs::path dir = tempDir("input_copy");
  fs::create_directories(dir);
  std::ofstream(dir / "p.task") << R"(fleet { planner tpu; }
var v: int = 1;
var seen: int = 0;
tree T(a: int, out b: int) {
  b = a + 10;
  seen = a;
}
tree main() { T(a = v, b -> v); }
)";
  Compiled c = compile(dir / "p.task");
  ASSERT_TRUE(c.bundle.problems.empty())
      << lower::describeProblems(c.bundle, c.compilation->sources());
  const TreeSpec spec = readTree(c.bundle.files.at("hosts/tpu.tree"));
  NodeRegistry registry;
  MockClock clock;
  TreeOptions o;
  o.registry = &registry;
  o.clock = &clock;
  Tree tree(spec, o);
  for (int k = 0; k < 10 && tree.status() != NodeStatus::Success; ++k) tree.tickOnce();
  ASSERT_EQ(tree.status(), NodeStatus::Success);
  auto value = [&](const char* name) {
    const std::int32_t slot = spec.blackboard.find(name);
    EXPECT_GE(slot, 0) << name;
    return *tree.blackboard().value(slot).get<std::int64_t>();
  };
  EXPECT_EQ(value("v"), 11);
  EXPECT_EQ(value("seen"), 1) << "`a` is v's value at the call, not v after `b = a + 10`";
}

TEST(Bundle, OneGoalFailingOnARobotDoesNotHaltItsOtherGoal) {
  const fs::path dir = tempDir("shared_robot");
  fs::create_directories(dir);
  std::ofstream(dir / "p.task") << R"(fleet {
  planner tpu;
  robot type Turtle { recovery = Recover; }
  robot r1: Turtle;
}
tree Recover() on robot { AlwaysSuccess(); }
action Work() on robot;
tree Bad() on robot {
  Work();  // RUNNING for a tick: Long's goal has arrived when Bad fails
  AlwaysFailure();
}
tree Long() on robot { keep_running { AlwaysSuccess(); } }
var started: int = 0;
tree main() {
  parallel all(max_failures = 2) {
    sequence {
      started = 1;  // keeps the parallel on the planner
      r1.Bad();
    }
    r1.Long();
  }
}
)";
  Compiled c = compile(dir / "p.task");
  ASSERT_TRUE(c.bundle.problems.empty())
      << lower::describeProblems(c.bundle, c.compilation->sources());
  ASSERT_EQ(lower::writeBundle(c.bundle, (dir / "b").string()), "");
  NodeRegistry registry;
  MockClock clock;
  transport::InProcessFleet fleet;
  ChannelDirectory planner_channels, robot_channels;
  LoadedBundle tpu = loadBundle(dir / "b", "tpu");
  LoadedBundle r1 = loadBundle(dir / "b", "r1");
  for (const ChannelSpec& ch : tpu.tree.channels)
    planner_channels.addClient(ch.name, fleet.channel(ch.name).client());
  for (const ChannelSpec& ch : r1.tree.channels)
    robot_channels.addServer(ch.name, fleet.channel(ch.name).server());
  TreeOptions po;
  po.registry = &registry;
  po.clock = &clock;
  po.channels = &planner_channels;
  Tree planner(tpu.tree, po);
  TreeOptions ro;
  ro.registry = &registry;
  ro.clock = &clock;
  ro.channels = &robot_channels;
  registerDoubles(*c.compilation->program(), r1.tree, registry);
  Tree robot(r1.tree, ro);
  struct Halts final : ExecutionObserver {
    std::vector<std::uint32_t> nodes;
    void onTicked(std::uint32_t, NodeStatus) override {}
    void onHalted(std::uint32_t node) override { nodes.push_back(node); }
  } halts;
  robot.setObserver(&halts);
  std::int32_t long_server = -1;
  for (std::size_t i = 0; i < r1.tree.nodes.size(); ++i) {
    const NodeSpec& n = r1.tree.nodes[i];
    if (n.kind == NodeKind::ServerRoot && n.name == "long") long_server = static_cast<int>(i);
  }
  ASSERT_GE(long_server, 0);
  const std::int32_t bad = planner.find("ParallelAll/Sequence");
  const std::int32_t long_client = planner.find("ParallelAll/long");
  ASSERT_GE(bad, 0);
  ASSERT_GE(long_client, 0);
  bool bad_failed = false;
  for (int k = 0; k < 20; ++k) {
    planner.tickOnce();
    bad_failed =
        bad_failed || planner.status(static_cast<std::uint32_t>(bad)) == NodeStatus::Failure;
    robot.tickOnce();
  }
  EXPECT_TRUE(bad_failed) << "Bad's failure reached the planner";
  EXPECT_EQ(planner.status(static_cast<std::uint32_t>(bad)), NodeStatus::Failure);
  EXPECT_EQ(planner.status(), NodeStatus::Running);
  EXPECT_EQ(planner.status(static_cast<std::uint32_t>(long_client)), NodeStatus::Running);
  // Long's goal is still being served: its server runs its body, never halted.
  const auto server = static_cast<std::uint32_t>(long_server);
  EXPECT_EQ(robot.status(server + 1), NodeStatus::Running) << "Long's body";
  for (std::uint32_t node : halts.nodes) {
    EXPECT_FALSE(node >= server && node < r1.tree.nodes[server].end)
        << "Long's server was halted at " << r1.tree.nodes[node].name;
  }
  EXPECT_EQ(robot.status(), NodeStatus::Running);
}

TEST(Bundle, ANamedRobotOfTheTypeRunsTheTypesTreeBesideItsOwn) {
  const fs::path dir = tempDir("named_each");
  fs::create_directories(dir / "src");
  std::ofstream(dir / "src/p.task") << R"(import std.nav;
fleet { planner tpu; robot type Turtle; robot r1: Turtle; robot *: Turtle; }
tree main() {
  parallel all {
    r1.Spin(angle = 1.0);
    for each r: Turtle { r.Spin(angle = 2.0); }
  }
}
)";
  Compiled c = compile(dir / "src/p.task");
  ASSERT_TRUE(c.bundle.problems.empty())
      << lower::describeProblems(c.bundle, c.compilation->sources());
  ASSERT_EQ(lower::writeBundle(c.bundle, (dir / "b").string()), "");
  NodeRegistry registry;
  MockClock clock;
  transport::InProcessFleet fleet;
  ChannelDirectory planner_channels;
  planner_channels.addClient("/r1/spin", fleet.channel("/r1/spin").client());
  LoadedBundle tpu = loadBundle(dir / "b", "tpu");
  TreeOptions po;
  po.registry = &registry;
  po.clock = &clock;
  po.channels = &planner_channels;
  po.robots = &fleet.directory();
  po.channel_factory = &fleet;
  Tree planner(tpu.tree, po);
  // r1: its own tree (/r1/spin) and the type's (/r1/spin_2 here); t9: the type's only.
  LoadedBundle own = loadBundle(dir / "b", "r1");
  LoadedBundle type_r1 = loadBundleForRobot(dir / "b", "Turtle", "r1");
  LoadedBundle type_t9 = loadBundleForRobot(dir / "b", "Turtle", "t9");
  ASSERT_EQ(own.tree.channels.size(), 1u);
  ASSERT_EQ(type_r1.tree.channels.size(), 1u);
  EXPECT_NE(own.tree.channels[0].name, type_r1.tree.channels[0].name);
  std::vector<std::unique_ptr<Tree>> robots;
  std::vector<ChannelDirectory> dirs(3);
  int k = 0;
  for (LoadedBundle* b : {&own, &type_r1, &type_t9}) {
    registerDoubles(*c.compilation->program(), b->tree, registry);
    for (const ChannelSpec& ch : b->tree.channels)
      dirs[static_cast<std::size_t>(k)].addServer(ch.name, fleet.channel(ch.name).server());
    TreeOptions o;
    o.registry = &registry;
    o.clock = &clock;
    o.channels = &dirs[static_cast<std::size_t>(k++)];
    robots.push_back(std::make_unique<Tree>(b->tree, o));
  }
  fleet.join("Turtle", "r1");
  fleet.join("Turtle", "t9");
  planner.tickOnce();
  for (auto& r : robots) r->tickOnce();
  const std::int32_t each = planner.find("ParallelAll/ForEach");
  ASSERT_GE(each, 0);
  EXPECT_EQ(planner.instanceRobots(static_cast<std::uint32_t>(each)),
            (std::vector<std::string>{"r1", "t9"}));
  // Every server got its goal: the robots' ServerRoots run their Spin.
  for (auto& r : robots) EXPECT_EQ(r->status(1), NodeStatus::Running) << r->host();
}

TEST(Bundle, AForEachBodyMayNotShareAVariableWithTheEnclosingTree) {
  const fs::path dir = tempDir("each_shared");
  fs::create_directories(dir);
  std::ofstream(dir / "p.task") << R"(import std.nav;
fleet { planner tpu; robot type Turtle; robot *: Turtle; }
var laps: int = 0;
tree main() {
  for each r: Turtle {
    r.Spin(angle = 1.0);
    laps = laps + 1;
  }
}
)";
  Compiled c = compile(dir / "p.task");
  ASSERT_EQ(c.bundle.problems.size(), 1u);
  EXPECT_NE(std::string(c.bundle.problems[0].what())
                .find("`laps` is declared outside the `for each` body that uses it"),
            std::string::npos)
      << c.bundle.problems[0].what();
  EXPECT_TRUE(c.bundle.files.empty());
}

class Corruption : public ::testing::Test {
 protected:
  void SetUp() override {
    Compiled c = compile(fs::path(CANOPY_SOURCE_DIR) / "examples/patrol/patrol.task");
    dir_ = tempDir("corrupt");
    ASSERT_EQ(lower::writeBundle(c.bundle, dir_.string()), "");
    ASSERT_EQ(writeAndLoadError(dir_, "r1"), "loaded");
  }
  void edit(const std::string& file, const std::string& from, const std::string& to) {
    std::string text = readAll(dir_ / file);
    const std::size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos);
    text.replace(at, from.size(), to);
    std::ofstream(dir_ / file, std::ios::binary) << text;
  }
  fs::path dir_;
};

TEST_F(Corruption, TruncatedTreeFile) {
  const std::string text = readAll(dir_ / "hosts/r1.tree");
  std::ofstream(dir_ / "hosts/r1.tree", std::ios::binary) << text.substr(0, text.size() / 2);
  EXPECT_EQ(writeAndLoadError(dir_, "r1"),
            "hosts/r1.tree: SHA-256 does not match the manifest (edited, truncated or corrupted)");
}

TEST_F(Corruption, TruncatedManifest) {
  const std::string text = readAll(dir_ / "manifest.json");
  std::ofstream(dir_ / "manifest.json", std::ios::binary) << text.substr(0, text.size() / 2);
  EXPECT_EQ(notJsonBecause(writeAndLoadError(dir_, "r1")), "A string is opened, but never closed.");
}

TEST_F(Corruption, FlippedByte) {
  std::string text = readAll(dir_ / "hosts/r1.tree");
  text[text.size() / 3] ^= 0x20;
  std::ofstream(dir_ / "hosts/r1.tree", std::ios::binary) << text;
  EXPECT_EQ(writeAndLoadError(dir_, "r1"),
            "hosts/r1.tree: SHA-256 does not match the manifest (edited, truncated or corrupted)");
}

TEST_F(Corruption, BumpedVersion) {
  edit("manifest.json", "\"canopy_bundle\": 1", "\"canopy_bundle\": 2");
  EXPECT_EQ(writeAndLoadError(dir_, "r1"),
            "manifest.json: bundle format version 2 is not supported (this runtime reads 1)");
}

TEST_F(Corruption, TopicEditedInTheManifestOnly) {
  edit("manifest.json", "\"command\": \"/r1/navigate/command\"",
       "\"command\": \"/r1/navigate2/command\"");
  EXPECT_EQ(writeAndLoadError(dir_, "r1"),
            "manifest.json: channel 1 topic `/r1/navigate2/command` does not match the channel "
            "`/r1/navigate` of hosts/r1.tree");
}

TEST_F(Corruption, ChannelRenamedInTheManifestOnly) {
  edit("manifest.json", "\"name\": \"/r1/navigate\"", "\"name\": \"/r1/go\"");
  EXPECT_EQ(writeAndLoadError(dir_, "r1"),
            "hosts/r1.tree: has no channel `/r1/go` (manifest channel 1)");
}

TEST_F(Corruption, FieldTypeEditedInTheManifestOnly) {
  edit("manifest.json", "\"type\": \"pose\"", "\"type\": \"float\"");
  EXPECT_EQ(writeAndLoadError(dir_, "tpu"),
            "hosts/tpu.tree: channel `/r1/navigate` command value 1 (`a1.goal`) is pose, the "
            "manifest says `goal` is float");
}

TEST_F(Corruption, DeletedHostFile) {
  fs::remove(dir_ / "hosts/r2.tree");
  EXPECT_EQ(writeAndLoadError(dir_, "r2"), "hosts/r2.tree: cannot be read (missing?)");
  EXPECT_EQ(writeAndLoadError(dir_, "r1"), "loaded");
}

TEST_F(Corruption, UnknownHost) {
  EXPECT_EQ(writeAndLoadError(dir_, "r9"), "manifest.json: has no host `r9`");
}

TEST_F(Corruption, AFloatWhereTheManifestNeedsAnInteger) {
  edit("manifest.json", "\"tick_ns\": 100000000", "\"tick_ns\": 1e8");
  EXPECT_NE(writeAndLoadError(dir_, "r1").find("`tick_ns` must be an integer"), std::string::npos)
      << writeAndLoadError(dir_, "r1");
}

TEST_F(Corruption, ATrailingCommaInTheManifest) {
  edit("manifest.json", "\"canopy_bundle\": 1,", "\"canopy_bundle\": 1,,");
  EXPECT_EQ(notJsonBecause(writeAndLoadError(dir_, "r1")),
            "The JSON document has an improper structure: missing or superfluous commas, braces, "
            "missing keys, etc.");
}

TEST_F(Corruption, InvalidUtf8InTheManifest) {
  edit("manifest.json", "\"compiler\": \"canopy",
       "\"compiler\": \"\xC3\x28"
       "canopy");
  EXPECT_EQ(notJsonBecause(writeAndLoadError(dir_, "r1")), "The input is not valid UTF-8");
}

// The manifest is read with simdjson and written with nlohmann-json: the reader must read what
// the writer writes, escapes and all, and refuse what is not JSON, saying why.
TEST(Manifest, EscapesAndUnicodeReadBackAsWritten) {
  BundleManifest m;
  m.compiler = "canopy \"0.1\"\\\n\t\x01 caf\xC3\xA9 \xF0\x9F\xA4\x96 /";
  m.sources.push_back({"dir with spaces/\xE2\x82\xACuro.task", "ab"});
  m.hosts.push_back({"tpu", "planner", "", Duration{5}, "hosts/tpu.tree", "00"});
  m.robot_types.push_back({"T", Duration{7}, "", true, "", ""});
  BundleChannel ch;
  ch.index = 1;
  ch.name = "/r1/go";
  ch.client = "tpu";
  ch.server = "r1";
  ch.command_topic = "/r1/go/command";
  ch.state_topic = "/r1/go/state";
  ch.status_topic = "/r1/go/status";
  ch.command = {{"goal", ValueType{BaseType::Pose2D, false}, ""},
                {"p", ValueType{BaseType::Opaque, false}, "Path"}};
  ch.state = {{"xs", ValueType{BaseType::Float, true}, ""}};
  m.channels.push_back(ch);
  EXPECT_EQ(readManifest(writeManifest(m)), m);
  // \u escapes, surrogate pairs and \/ as other writers may produce them.
  const std::string escaped = R"({"canopy_bundle": 1, "compiler": "a\u00e9\ud83e\udd16\/b",
    "sources": [], "hosts": [], "robot_types": [], "channels": []})";
  EXPECT_EQ(readManifest(escaped).compiler, "a\xC3\xA9\xF0\x9F\xA4\x96/b");
}

TEST(Manifest, WhatIsNotJsonIsRejected) {
  const std::string ok =
      R"({"canopy_bundle": 1, "compiler": "c", "sources": [], "hosts": [], "robot_types": [],
          "channels": []})";
  EXPECT_EQ(readManifest(ok).compiler, "c");
  for (const std::string& bad : std::vector<std::string>{
           ok + "x",                                          // trailing garbage
           ok.substr(0, ok.size() - 1),                       // truncated
           R"({"canopy_bundle": 01})",                        // leading zero
           R"({"canopy_bundle": 1, "compiler": "a\q"})",      // unknown escape
           R"({"canopy_bundle": 1, "compiler": "\ud800"})",   // lone surrogate
           std::string(R"({"compiler": "a)") + '\n' + "\"}",  // raw control character
           R"({"canopy_bundle": 1 "compiler": "c"})",         // missing comma
           R"({canopy_bundle: 1})",                           // unquoted key
           R"([1, 2,])",                                      // trailing comma
           std::string(100000, '['),                          // nesting too deep, and no crash
           "",
       }) {
    try {
      readManifest(bad);
      ADD_FAILURE() << "accepted: " << bad.substr(0, 60);
    } catch (const BundleError& e) {
      EXPECT_NE(notJsonBecause(e.what()), "") << e.what() << bad.substr(0, 60);
    }
  }
  try {
    readManifest("[]");
    ADD_FAILURE() << "an array is no manifest";
  } catch (const BundleError& e) {
    EXPECT_EQ(std::string(e.what()), "manifest.json: the manifest has no `canopy_bundle`");
  }
}

}  // namespace
}  // namespace canopy

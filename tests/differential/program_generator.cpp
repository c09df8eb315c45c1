#include "program_generator.h"

#include <fmt/format.h>

#include <algorithm>
#include <random>
#include <set>

namespace canopy::differential {

namespace {

/// One generated node, printed once per variant.
struct G {
  enum class Shape { Block, Decorator, Leaf, Call, If, While };
  Shape shape = Shape::Leaf;
  std::string label;
  std::string head;   ///< `sequence`, `repeat(2)`, a call without its robot, `check ...`
  std::string robot;  ///< The robot a leaf or template call runs on ("" = its tree's host).
  std::string cond;   ///< If / While: the condition without its robot.
  std::string cond_robot;
  std::vector<G> children;
};

enum class Mode { Planner, OnRobot, Template };

/// Where a node is being generated.
struct Context {
  Mode mode = Mode::Planner;
  std::string robot;         ///< OnRobot: every leaf runs on it.
  bool allow_remote = true;  ///< Planner: may place children on robots.
  int depth = 0;
  int vars = -1;  ///< Planner: the variable group of this (sequential) branch.
  int template_index = 0;
  std::vector<std::string> robots;  ///< Robots this branch may use (one_robot_per_branch).
  /// Under a `parallel all` that may have children on robots: a skipped child is ticked again
  /// on every tick, so how often depends on how long the remote children take.
  bool no_skip = false;
};

/// The array constants `c<k>` of programs with array values; every array is one of them, so
/// none is empty and `x[0]` is always in range.
const std::vector<std::string> kArrayConstants = {"[0]", "[1, 2]", "[3, 4, 0]"};

bool timingSensitive(const std::string& kind) {
  static const std::set<std::string> kInds = {
      "reactive sequence", "reactive fallback", "parallel", "pipeline", "while", "timeout"};
  return kInds.count(kind) > 0;
}

class Generator {
 public:
  Generator(std::uint64_t seed, const GeneratorOptions& options) : rng_(seed), options_(options) {}

  GeneratedProgram run(std::uint64_t seed) {
    GeneratedProgram out;
    out.seed = seed;
    const int robots = pick(1, 3);
    out.robots = robots;
    const int planner_ticks[] = {50, 70, 100};
    const int robot_ticks[] = {20, 30, 40, 50, 70, 100, 150};
    std::string fleet = "fleet {\n";
    fleet += fmt::format("  planner tpu {{ tick = {}ms; }}\n", planner_ticks[pick(0, 2)]);
    for (int r = 1; r <= robots; ++r) {
      fleet += fmt::format("  robot type B{} {{ tick = {}ms; }}\n", r, robot_ticks[pick(0, 6)]);
      fleet += fmt::format("  robot r{}: B{};\n", r, r);
      robots_.push_back(fmt::format("r{}", r));
    }
    fleet += "}\n";

    const int templates = pick(1, 3);
    for (int k = 1; k <= templates; ++k) {
      Context c;
      c.mode = Mode::Template;
      c.template_index = k;
      c.depth = 1;
      template_may_skip_ = false;
      G body = node(c);
      if (options_.templates_write_outputs) {
        G seq;
        seq.shape = G::Shape::Block;
        seq.label = newLabel("sequence");
        seq.head = "sequence";
        seq.children.push_back(leaf(fmt::format("b = a + {}", pick(0, 3)), "assign"));
        if (options_.array_arguments) {
          seq.children.push_back(
              leaf(fmt::format("ys = {}", chance(0.3) ? "xs" : arrayConstant()), "assign"));
        }
        seq.children.push_back(std::move(body));
        body = std::move(seq);
      }
      templates_.push_back(std::move(body));
      templates_may_skip_.push_back(template_may_skip_ && !options_.templates_write_outputs);
    }

    Context top;
    top.robots = robots_;
    top.vars = newGroup();
    G main = node(top);

    for (int pass = 0; pass < 2; ++pass) {
      const bool split = pass == 0;
      std::string text = "// canopy_differential seed " + std::to_string(seed) +
                         (split ? " (split)\n" : " (every node on the planner)\n") + fleet;
      for (std::size_t v = 0; v < var_init_.size(); ++v) {
        text += fmt::format("var v{}: int = {};\n", v, var_init_[v]);
      }
      if (options_.array_arguments) {
        for (std::size_t k = 0; k < kArrayConstants.size(); ++k) {
          text += fmt::format("const c{}: int[] = {};\n", k, kArrayConstants[k]);
        }
      }
      for (std::size_t w = 0; w < array_init_.size(); ++w) {
        text += fmt::format("var w{}: int[] = {};\n", w, kArrayConstants[array_init_[w]]);
      }
      const char* arrays = options_.array_arguments ? ", xs: int[], out ys: int[]" : "";
      for (std::size_t k = 0; k < templates_.size(); ++k) {
        text += fmt::format("tree T{}(a: int, out b: int{}){} {{\n", k + 1, arrays,
                            split ? " on robot" : "");
        print(templates_[k], 1, split, text);
        text += "}\n";
      }
      text += "tree main() {\n";
      print(main, 1, split, text);
      text += "}\n";
      (split ? out.split_source : out.unsplit_source) = std::move(text);
    }
    describe(main, out.labels);
    for (const G& t : templates_) describe(t, out.labels);
    return out;
  }

 private:
  int pick(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  bool chance(double p) { return std::uniform_real_distribution<double>(0, 1)(rng_) < p; }
  template <class T>
  const T& among(const std::vector<T>& v) {
    return v[static_cast<std::size_t>(pick(0, static_cast<int>(v.size()) - 1))];
  }

  std::string newLabel(const std::string& kind) {
    std::string l = fmt::format("n{}", ++nodes_);
    kinds_[l] = kind;
    return l;
  }
  int newGroup() {
    groups_.emplace_back();
    array_groups_.emplace_back();
    return static_cast<int>(groups_.size()) - 1;
  }
  std::string arrayConstant() {
    return fmt::format("c{}", pick(0, static_cast<int>(kArrayConstants.size()) - 1));
  }
  std::string freshArrayVar(const Context& c) {
    array_groups_[static_cast<std::size_t>(c.vars)].push_back(static_cast<int>(array_init_.size()));
    array_init_.push_back(pick(0, static_cast<int>(kArrayConstants.size()) - 1));
    return fmt::format("w{}", array_init_.size() - 1);
  }
  /// A planner array variable of the branch's group (sometimes a new one).
  std::string arrayVar(const Context& c) {
    const std::vector<int>& g = array_groups_[static_cast<std::size_t>(c.vars)];
    if (g.empty() || chance(0.3)) return freshArrayVar(c);
    return fmt::format("w{}", among(g));
  }
  std::string freshVar(const Context& c) {
    groups_[static_cast<std::size_t>(c.vars)].push_back(static_cast<int>(var_init_.size()));
    var_init_.push_back(pick(0, 4));
    return fmt::format("v{}", var_init_.size() - 1);
  }
  /// A planner variable of the branch's group (sometimes a new one).
  std::string var(const Context& c) {
    std::vector<int>& g = groups_[static_cast<std::size_t>(c.vars)];
    if (g.empty() || chance(0.3)) {
      g.push_back(static_cast<int>(var_init_.size()));
      var_init_.push_back(pick(0, 4));
    }
    return fmt::format("v{}", among(g));
  }

  static std::string script(std::mt19937_64& rng, const char* finals, int max_running) {
    std::string s(std::uniform_int_distribution<int>(0, max_running)(rng), 'R');
    const std::string f = finals;
    s += f[std::uniform_int_distribution<std::size_t>(0, f.size() - 1)(rng)];
    return s;
  }
  std::string letters(const char* alphabet, int max) {
    const std::string a = alphabet;
    std::string s;
    for (int i = pick(1, max); i > 0; --i) s += a[static_cast<std::size_t>(pick(0, 1))];
    if (chance(0.1) && a.size() > 2) s += a[2];
    return s;
  }

  G leaf(std::string head, const std::string& kind, std::string robot = {}) {
    G g;
    g.shape = G::Shape::Leaf;
    g.label = newLabel(robot.empty() ? kind : robot + "." + kind);
    g.head = std::move(head);
    g.robot = std::move(robot);
    return g;
  }

  /// Whether nodes generated in `c` may return SKIPPED. A template body that may is marked, so
  /// that no call to it is placed where SKIPPED is not allowed.
  bool maySkip(const Context& c, const std::string& robot) {
    if (c.no_skip) return false;
    const bool may = options_.remote_skipped || (c.mode == Mode::Planner && robot.empty());
    if (may && c.mode == Mode::Template) template_may_skip_ = true;
    return may;
  }

  std::string scripted(std::string& kind, bool skip) {
    switch (pick(0, 3)) {
      case 0:
      case 1:
        kind = "ScriptedAction";
        return fmt::format("ScriptedAction(script = \"{}\")",
                           script(rng_, skip ? "SSFFK" : "SF", 3));
      case 2:
        kind = "ScriptedSyncAction";
        return fmt::format("ScriptedSyncAction(script = \"{}\")", letters(skip ? "SFK" : "SF", 3));
      default:
        kind = "ScriptedCondition";
        return fmt::format("ScriptedCondition(script = \"{}\")", letters("SF", 3));
    }
  }

  std::string leafRobot(const Context& c) {
    if (c.mode == Mode::OnRobot) return c.robot;
    if (c.mode == Mode::Planner && c.allow_remote && !c.robots.empty() && chance(0.5)) {
      return among(c.robots);
    }
    return {};
  }

  /// A template call from `c`, or an empty label when no template can be called.
  G templateCall(const Context& c, const std::string& robot) {
    const int limit =
        c.mode == Mode::Template ? c.template_index - 1 : static_cast<int>(templates_.size());
    G g;
    // A call returns its body's status: under a concurrent `parallel all`, only bodies that
    // never return SKIPPED.
    std::vector<int> callable;
    for (int k = 1; k <= limit; ++k) {
      if (!c.no_skip || !templates_may_skip_[static_cast<std::size_t>(k - 1)])
        callable.push_back(k);
    }
    if (callable.empty()) return g;
    const int k = among(callable);
    if (c.mode == Mode::Template && templates_may_skip_[static_cast<std::size_t>(k - 1)]) {
      template_may_skip_ = true;
    }
    std::string a, b;
    if (c.mode == Mode::Template) {
      a = chance(0.5) ? "a" : fmt::format("a + {}", pick(1, 2));
      b = "b";
    } else {
      const std::string in = var(c);
      a = chance(0.5) ? in : fmt::format("{} + {}", in, pick(1, 2));
      b = var(c);
      if (b == in && !options_.aliased_arguments) b = freshVar(c);
    }
    std::string arrays;
    if (options_.array_arguments) {
      std::string xs, ys;
      if (c.mode == Mode::Template) {
        xs = chance(0.2) ? arrayConstant() : "xs";
        if (xs == "xs" && options_.aliased_arguments && chance(0.5)) xs = "ys";
        ys = "ys";
      } else {
        xs = chance(0.2) ? arrayConstant() : arrayVar(c);
        const bool alias = options_.aliased_arguments && xs[0] == 'w' && chance(0.5);
        ys = alias ? xs : arrayVar(c);
        if (ys == xs && !options_.aliased_arguments) ys = freshArrayVar(c);
      }
      arrays = fmt::format(", xs = {}, ys -> {}", xs, ys);
    }
    g.shape = G::Shape::Call;
    g.label = newLabel(robot.empty() ? fmt::format("T{}", k) : fmt::format("{}.T{}", robot, k));
    g.head = fmt::format("T{}(a = {}, b -> {}{})", k, a, b, arrays);
    g.robot = robot;
    return g;
  }

  G leafNode(const Context& c) {
    const std::string robot = leafRobot(c);
    const int choice = pick(0, 9);
    if (choice <= 1 && (c.mode != Mode::Planner || !robot.empty())) {
      // Templates are generated before main, so only earlier ones exist inside a template.
      if (c.mode != Mode::Template || c.template_index > 1) {
        G call = templateCall(c, c.mode == Mode::Template ? std::string() : robot);
        if (!call.label.empty()) return call;
      }
    }
    if (robot.empty() && c.mode != Mode::OnRobot) {
      if (choice == 2) return leaf(chance(0.5) ? "AlwaysSuccess()" : "AlwaysFailure()", "always");
      if (choice == 3 && c.mode == Mode::Planner && options_.time_nodes) {
        return leaf(fmt::format("Wait({}ms)", pick(0, 3) * 40), "Wait");
      }
      if ((choice == 4 || choice == 5) && options_.array_arguments &&
          chance(c.mode == Mode::Template ? 0.8 : 0.4)) {
        return arrayLeaf(c, choice == 4);
      }
      if (choice == 4) {
        const std::string v = c.mode == Mode::Template ? (chance(0.5) ? "a" : "b") : var(c);
        const char* ops[] = {">", "<", "==", "!="};
        return leaf(fmt::format("check {} {} {}", v, ops[pick(0, 3)], pick(0, 4)), "check");
      }
      if (choice == 5) {
        const std::string v = c.mode == Mode::Template ? "b" : var(c);
        const std::string from = c.mode == Mode::Template ? (chance(0.5) ? "a" : "b") : v;
        return leaf(fmt::format("{} = {} + {}", v, from, pick(1, 2)), "assign");
      }
    }
    std::string kind;
    std::string head = scripted(kind, maySkip(c, robot));
    return leaf(std::move(head), kind, robot);
  }

  /// A check of an array's first element or length, or a whole-array assignment.
  G arrayLeaf(const Context& c, bool check) {
    const bool in_template = c.mode == Mode::Template;
    if (check) {
      const std::string v = in_template ? (chance(0.7) ? "xs" : "ys") : arrayVar(c);
      const char* ops[] = {">", "<", "==", "!="};
      const std::string operand = chance(0.5) ? v + "[0]" : "len(" + v + ")";
      return leaf(fmt::format("check {} {} {}", operand, ops[pick(0, 3)], pick(0, 4)), "check");
    }
    const std::string to = in_template ? "ys" : arrayVar(c);
    std::string from = chance(0.5) ? arrayConstant() : in_template ? "xs" : arrayVar(c);
    return leaf(fmt::format("{} = {}", to, from), "assign");
  }

  std::string condition(const Context& c, std::string& robot) {
    robot = leafRobot(c);
    if (robot.empty() && c.mode == Mode::Planner && chance(0.3)) {
      return fmt::format("{} > {}", var(c), pick(0, 3));
    }
    if (robot.empty() && c.mode == Mode::Template && chance(0.3)) {
      return fmt::format("a > {}", pick(0, 3));
    }
    // Not negated: the backend cannot lower `!Call()` yet (see the README).
    return fmt::format("ScriptedCondition(script = \"{}\")", letters("SF", 3));
  }

  G node(Context c) {
    const bool top = c.mode == Mode::Planner && c.depth == 0;
    if (!top && (c.depth >= options_.max_depth || nodes_ >= options_.max_nodes || chance(0.25))) {
      return leafNode(c);
    }
    static const std::vector<std::string> kComposites = {
        "sequence",          "memory sequence", "fallback",     "reactive sequence",
        "reactive fallback", "parallel",        "parallel all", "pipeline",
        "round_robin",       "recovery",        "if",           "while"};
    static const std::vector<std::string> kDecorators = {
        "repeat",  "retry", "invert", "force success", "force failure",
        "timeout", "delay", "once",   "throttle",      "keep_running"};
    std::string kind = chance(0.6) ? among(kComposites) : among(kDecorators);
    auto is_time_based = [](const std::string& k) {
      return k == "timeout" || k == "delay" || k == "throttle";
    };
    if (is_time_based(kind) && (c.mode != Mode::Planner || !options_.time_nodes)) kind = "invert";
    if (kind == "once" && !maySkip(c, {})) kind = "force success";
    const bool time_based = is_time_based(kind);

    Context child = c;
    child.depth = c.depth + 1;
    // A `once` whose child is on a robot moves there, and its SKIPPED would cross a channel.
    if (kind == "once" && !options_.remote_skipped) child.allow_remote = false;
    if (c.mode == Mode::Planner && c.allow_remote && timingSensitive(kind)) {
      // Its children must stay on its host: the planner, or one robot it moves to.
      if (!c.robots.empty() && !time_based && chance(0.5)) {
        child.mode = Mode::OnRobot;
        child.robot = among(c.robots);
      } else {
        child.allow_remote = false;
      }
    }

    G g;
    g.label = newLabel(kind);
    const bool concurrent = kind == "parallel" || kind == "parallel all" || kind == "pipeline";
    auto children = [&](int n) {
      std::vector<std::string> pool = child.robots;
      std::shuffle(pool.begin(), pool.end(), rng_);
      for (int i = 0; i < n; ++i) {
        Context cc = child;
        if (kind == "parallel all" && c.mode == Mode::Planner && c.allow_remote) {
          cc.no_skip = true;
        }
        if (concurrent && c.mode != Mode::Template) {
          cc.vars = newGroup();
          if (options_.one_robot_per_branch && child.mode == Mode::Planner) {
            cc.robots.clear();
            if (static_cast<std::size_t>(i) < pool.size()) cc.robots.push_back(pool[i]);
          }
        }
        g.children.push_back(node(cc));
      }
    };

    if (kind == "if" || kind == "while") {
      g.shape = kind == "if" ? G::Shape::If : G::Shape::While;
      g.head = kind;
      g.cond = condition(child, g.cond_robot);
      children(chance(0.7) ? 2 : 1);
      return g;
    }
    if (std::find(kComposites.begin(), kComposites.end(), kind) != kComposites.end()) {
      g.shape = G::Shape::Block;
      const int n = kind == "recovery" ? 2 : pick(2, 3);
      g.head = kind;
      if (kind == "parallel") {
        const int s = chance(0.2) ? -1 : pick(1, n);
        const int f = chance(0.2) ? -1 : pick(1, n);
        g.head = fmt::format("parallel(success = {}, failure = {})", s, f);
      } else if (kind == "parallel all") {
        g.head = fmt::format("parallel all(max_failures = {})", pick(1, n));
      } else if (kind == "recovery") {
        g.head = fmt::format("recovery(retries = {})", pick(1, 2));
      }
      children(n);
      return g;
    }
    g.shape = G::Shape::Decorator;
    if (kind == "repeat" || kind == "retry") {
      g.head = fmt::format("{}({})", kind, pick(1, 3));
    } else if (time_based) {
      g.head = fmt::format("{}({}ms)", kind, pick(0, 8) * 25);
    } else {
      g.head = kind;
    }
    if (kind == "keep_running") {
      // KeepRunningUntilFailure stops only when its child fails: end with a leaf that does.
      G seq;
      seq.shape = G::Shape::Block;
      seq.label = newLabel("sequence");
      seq.head = "sequence";
      seq.children.push_back(node(child));
      const std::string robot = child.mode == Mode::OnRobot ? child.robot : std::string();
      seq.children.push_back(
          leaf(fmt::format("ScriptedSyncAction(script = \"{}F\")", std::string(pick(0, 2), 'S')),
               "ScriptedSyncAction", robot));
      g.children.push_back(std::move(seq));
      return g;
    }
    children(1);
    return g;
  }

  void print(const G& g, int indent, bool split, std::string& out) const {
    const std::string pad(static_cast<std::size_t>(indent) * 2, ' ');
    out += pad + "/// " + g.label + "\n";
    const std::string robot = split && !g.robot.empty() ? g.robot + "." : "";
    switch (g.shape) {
      case G::Shape::Leaf:
      case G::Shape::Call:
        out += pad + robot + g.head + ";\n";
        return;
      case G::Shape::Block:
      case G::Shape::Decorator:
        out += pad + g.head + " {\n";
        for (const G& c : g.children) print(c, indent + 1, split, out);
        out += pad + "}\n";
        return;
      case G::Shape::If:
      case G::Shape::While: {
        std::string cond = g.cond;
        if (split && !g.cond_robot.empty()) {
          const bool negated = cond.starts_with('!');
          cond = (negated ? "!" : "") + g.cond_robot + "." + cond.substr(negated ? 1 : 0);
        }
        out += pad + g.head + " " + cond + " {\n";
        print(g.children[0], indent + 1, split, out);
        if (g.children.size() > 1) {
          out += pad + "} else {\n";
          print(g.children[1], indent + 1, split, out);
        }
        out += pad + "}\n";
        return;
      }
    }
  }

  static bool remote(const G& g) {
    if (!g.robot.empty() || !g.cond_robot.empty()) return true;
    return std::any_of(g.children.begin(), g.children.end(), remote);
  }

  void describe(const G& g, std::map<std::string, LabelInfo>& out) const {
    LabelInfo& info = out[g.label];
    info.kind = kinds_.at(g.label);
    for (const G& c : g.children) {
      info.children.push_back(c.label);
      info.remote_children.push_back(remote(c));
      describe(c, out);
    }
    info.concurrent = info.kind == "parallel all" && remote(g);
  }

  std::mt19937_64 rng_;
  GeneratorOptions options_;
  int nodes_ = 0;
  std::map<std::string, std::string> kinds_;
  std::vector<std::string> robots_;
  std::vector<G> templates_;
  std::vector<bool> templates_may_skip_;  ///< per template: its body may return SKIPPED
  bool template_may_skip_ = false;        ///< the template being generated may return SKIPPED
  std::vector<std::vector<int>> groups_;
  std::vector<int> var_init_;
  std::vector<std::vector<int>> array_groups_;  ///< per group: its array variables
  std::vector<int> array_init_;                 ///< per array variable: its constant's index
};

}  // namespace

GeneratedProgram generateProgram(std::uint64_t seed, const GeneratorOptions& options) {
  return Generator(seed, options).run(seed);
}

}  // namespace canopy::differential

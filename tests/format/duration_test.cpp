// One duration syntax (format/duration.h) through every place that reads one: a `.task`
// literal, a tree file's value, the agent's --tick and `canopy trace --at`. Each gets the same
// table and must give the same value or refuse.

#include "canopy/format/duration.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <limits>

#include "../engine/test_support.h"
#include "canopy/agent/agent_options.h"
#include "canopy/compiler/syntax/parse.h"
#include "canopy/engine/transition_log.h"
#include "canopy/format/tree_format.h"

namespace canopy {
namespace {

using format::Duration;
using namespace std::chrono_literals;

/// A value, or none for a refusal.
using Reading = std::optional<Duration>;

Reading fromTaskLiteral(const std::string& text) {
  SourceManager sources;
  const FileId id = sources.add("d.task", "const d: duration = " + text + ";\n");
  DiagnosticEngine diags(sources);
  const auto module = parseModule(sources.file(id), diags);
  if (diags.hasErrors() || module->decls.size() != 1) return std::nullopt;
  const auto& init = static_cast<const ast::ConstDecl&>(*module->decls[0]).var.init;
  if (!init || init->kind != ast::ExprKind::Duration) return std::nullopt;
  return Duration{static_cast<const ast::DurationLit&>(*init).nanoseconds};
}

Reading fromTreeFile(const std::string& text) {
  try {
    const format::TreeSpec spec =
        format::readTree("canopy-tree 1\nslot d duration = " + text + "\ntree\nAlwaysSuccess a\n");
    const Duration* d = spec.blackboard.slots.at(0).initial.get<Duration>();
    return d ? Reading(*d) : std::nullopt;
  } catch (const format::SpecError&) {
    return std::nullopt;
  }
}

Reading fromAgentOption(const std::string& text) {
  try {
    return agent::parseOptionDuration("--tick", text);
  } catch (const agent::OptionError&) {
    return std::nullopt;
  }
}

/// `canopy trace LOG --at TEXT`: exit 0, or 2 with format's reason on stderr.
class TraceOption {
 public:
  TraceOption()
      : log_(std::filesystem::temp_directory_path() /
             ("duration_test." + std::to_string(::getpid()) + ".cnpytrc")) {
    engine::EngineFixture f;
    format::TreeBuilder b("r1");
    b.sequence("root").alwaysSuccess("a").end();
    auto tree = f.make(b);
    engine::TransitionLog log(log_.string(), *tree);
    tree->setTransitionLog(&log);
    tree->tickOnce();
    tree->setTransitionLog(nullptr);
  }
  ~TraceOption() { std::filesystem::remove(log_); }

  Reading read(const std::string& text, std::string& stderr_text) const {
    const std::string command = std::string(CANOPY_BIN) + " trace " + log_.string() + " --at '" +
                                text + "' 2>&1 >/dev/null";
    FILE* pipe = ::popen(command.c_str(), "r");
    char buffer[512];
    stderr_text.clear();
    while (std::fgets(buffer, sizeof buffer, pipe)) stderr_text += buffer;
    const int status = ::pclose(pipe);
    // The log starts at 0: a time that parses prints the tree's state and exits 0.
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return Duration{-1};
    return std::nullopt;
  }

 private:
  std::filesystem::path log_;
};

struct Row {
  const char* text;
  Reading literal;  ///< In a program and a tree file.
  Reading option;   ///< On the command line.
};

constexpr auto kMax = std::numeric_limits<std::int64_t>::max();

const Row kTable[] = {
    {"100ns", 100ns, 100ns},
    {"250us", 250us, 250us},
    {"500ms", 500ms, 500ms},
    {"2s", 2s, 2s},
    {"1.5min", 90s, 90s},
    {"1h", 1h, 1h},
    {"0.25us", 250ns, 250ns},
    {"1_000ms", 1s, 1s},
    {"0s", 0s, 0s},
    {"9223372036854775807ns", Duration{kMax}, Duration{kMax}},
    {"2562047h", 2562047h, 2562047h},
    // Refused everywhere: past 64 bits, finer than a nanosecond, not a duration's syntax.
    {"9223372036854775808ns", {}, {}},
    {"2562048h", {}, {}},
    {"99999999999999999999ms", {}, {}},
    {"1.5ns", {}, {}},
    {"0.0000000001s", {}, {}},
    {"1e3ms", {}, {}},
    {"1.ms", {}, {}},
    {"5ks", {}, {}},
    {"5sec", {}, {}},
    {"1__0ms", {}, {}},
    // A bare number is seconds on the command line only; a sign only in a value.
    {"5", {}, 5s},
    {"0.05", {}, 50ms},
};

TEST(Duration, EveryEntryPointReadsTheTableAlike) {
  const TraceOption trace;
  for (const Row& row : kTable) {
    SCOPED_TRACE(row.text);
    EXPECT_EQ(fromTaskLiteral(row.text), row.literal);
    EXPECT_EQ(fromTreeFile(row.text), row.literal);
    EXPECT_EQ(fromAgentOption(row.text), row.option);
    std::string trace_error;
    EXPECT_EQ(trace.read(row.text, trace_error).has_value(), row.option.has_value()) << trace_error;
    const format::DurationParse parsed =
        format::parseDuration(row.text, format::DurationSyntax::Option);
    if (!parsed) {
      EXPECT_NE(trace_error.find(parsed.error), std::string::npos) << trace_error;
    }
  }
}

TEST(Duration, RefusalsSayWhy) {
  EXPECT_EQ(format::parseDuration("9223372036854775808ns").problem,
            format::DurationProblem::OutOfRange);
  EXPECT_EQ(format::parseDuration("1.5ns").problem, format::DurationProblem::FinerThanANanosecond);
  EXPECT_EQ(format::parseDuration("5 ms").problem, format::DurationProblem::Syntax);
  EXPECT_EQ(format::parseDuration("").problem, format::DurationProblem::Syntax);
  EXPECT_EQ(format::parseDuration("-5ms", format::DurationSyntax::Option).problem,
            format::DurationProblem::Syntax);
  EXPECT_EQ(format::parseDuration("-5ms", format::DurationSyntax::Option).error,
            "`-5ms` is negative (an option's time is 0 or more)");
  EXPECT_NE(format::parseDuration("5x").error.find("ns, us, ms, s, min, h"), std::string::npos);
  // The .task literal reports format's sentence as E0007.
  SourceManager sources;
  const FileId id = sources.add("d.task", "const d: duration = 1.5ns;\n");
  DiagnosticEngine diags(sources);
  parseModule(sources.file(id), diags);
  ASSERT_EQ(diags.sorted().size(), 1u);
  EXPECT_EQ(diags.sorted()[0].message, format::parseDuration("1.5ns").error);
}

TEST(Duration, ValuesMayBeNegativeOptionsMayNot) {
  EXPECT_EQ(fromTreeFile("-5ms"), Reading(-5ms));
  EXPECT_EQ(fromTreeFile("-9223372036854775808ns"),
            Reading(Duration{std::numeric_limits<std::int64_t>::min()}));
  EXPECT_EQ(fromTreeFile("-9223372036854775809ns"), std::nullopt);
  EXPECT_EQ(fromAgentOption("-5ms"), std::nullopt);
}

TEST(Duration, FormattedTextReadsBackAsTheSameValue) {
  const std::pair<Duration, const char*> cases[] = {
      {2s, "2s"},
      {1500us, "1500us"},
      {-5ms, "-5ms"},
      {0ns, "0ns"},
      {90s, "90s"},
      {Duration{kMax}, "9223372036854775807ns"},
      {Duration{std::numeric_limits<std::int64_t>::min()}, "-9223372036854775808ns"},
  };
  for (const auto& [value, text] : cases) {
    EXPECT_EQ(format::formatDuration(value), text);
    EXPECT_EQ(format::parseDuration(format::formatDuration(value)).value, value);
  }
}

}  // namespace
}  // namespace canopy

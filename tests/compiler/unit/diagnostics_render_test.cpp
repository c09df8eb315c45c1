#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "canopy/compiler/syntax/diagnostics.h"

namespace canopy {
namespace {

TEST(Render, SortsDeduplicatesAndDrawsTheCaret) {
  SourceManager sources;
  FileId f = sources.add("t.task", "tree main() {\n  Foo(bar);\n}\n");
  DiagnosticEngine diags(sources);
  diags.report(DiagCode::E0100, {f, {2, 7}, {2, 10}}, "unknown name `bar`");
  diags.report(DiagCode::E0100, {f, {2, 3}, {2, 6}}, "unknown name `Foo`");
  diags.report(DiagCode::E0100, {f, {2, 7}, {2, 10}}, "unknown name `bar`");
  std::ostringstream out;
  diags.printText(out, {});
  EXPECT_EQ(out.str(),
            "t.task:2:3: error[E0100]: unknown name `Foo`\n"
            " 2 |   Foo(bar);\n"
            "   |   ^~~\n"
            "t.task:2:7: error[E0100]: unknown name `bar`\n"
            " 2 |   Foo(bar);\n"
            "   |       ^~~\n"
            "3 errors generated.\n");
}

TEST(Render, CutsLongLinesAroundTheCaret) {
  SourceManager sources;
  std::string line = std::string(5000, 'a') + "!" + std::string(5000, 'b');
  FileId f = sources.add("long.task", line);
  DiagnosticEngine diags(sources);
  diags.report(DiagCode::E0002, {f, {1, 5001}, {1, 5002}}, "unexpected character `!`");
  std::ostringstream out;
  diags.printText(out, {.color = false, .max_line_width = 80});
  std::string text = out.str();
  EXPECT_LT(text.size(), 400u) << text;
  EXPECT_NE(text.find("...aaaa"), std::string::npos);
  EXPECT_NE(text.find("a!b"), std::string::npos);
  // The caret sits under the `!`.
  std::size_t shown = text.find('\n') + 1;
  std::size_t bang = text.find('!', shown) - shown;
  std::size_t caret_line = text.find('\n', shown) + 1;
  EXPECT_EQ(text.find('^', caret_line) - caret_line, bang);
}

TEST(Render, JsonCarriesRangesAndNotes) {
  SourceManager sources;
  FileId f = sources.add("t.task", "x\n");
  DiagnosticEngine diags(sources);
  diags.report(DiagCode::E0101, {f, {1, 1}, {1, 2}}, "`x` is already defined")
      .notes.push_back({{f, {1, 1}, {1, 2}}, "first here"});
  std::ostringstream out;
  diags.printJson(out);
  auto j = nlohmann::json::parse(out.str());
  ASSERT_EQ(j.size(), 1u);
  EXPECT_EQ(j[0]["code"], "E0101");
  EXPECT_EQ(j[0]["severity"], "error");
  EXPECT_EQ(j[0]["range"]["line"], 1);
  EXPECT_EQ(j[0]["range"]["endColumn"], 2);
  EXPECT_EQ(j[0]["notes"][0]["message"], "first here");
}

TEST(ClosestMatch, SuggestsOnlyLikelyTypos) {
  std::vector<std::string> names = {"Navigate", "ComputePathToPose", "Spin"};
  EXPECT_EQ(closestMatch("Navgate", names), "Navigate");
  EXPECT_EQ(closestMatch("navigate", names), "Navigate");
  EXPECT_EQ(closestMatch("Spn", names), "Spin");
  EXPECT_EQ(closestMatch("Dock", names), "");
  EXPECT_EQ(closestMatch("Navigate", names), "");
}

}  // namespace
}  // namespace canopy

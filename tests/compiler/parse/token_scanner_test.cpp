// The hand-written scanner must produce exactly the tokens of the ANTLR lexer
// generated from CanopyLexer.g4: same type, channel, text, line, column and
// code-point indices, on every .task file in the repository and on random
// input built from the characters that matter to the lexer.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "CanopyLexer.h"
#include "TokenScanner.h"

namespace canopy::parse {
namespace {

std::string describe(const antlr4::Token& t) {
  std::ostringstream out;
  out << "type " << t.getType() << " channel " << t.getChannel() << " at " << t.getLine() << ':'
      << t.getCharPositionInLine() << " [" << t.getStartIndex() << ',' << t.getStopIndex() << "] `"
      << t.getText() << '`';
  return out.str();
}

std::vector<std::string> antlrTokens(const std::string& text) {
  antlr4::ANTLRInputStream input(text);
  grammar::CanopyLexer lexer(&input);
  lexer.removeErrorListeners();
  std::vector<std::string> out;
  for (;;) {
    std::unique_ptr<antlr4::Token> t = lexer.nextToken();
    out.push_back(describe(*t));
    if (t->getType() == antlr4::Token::EOF) break;
  }
  return out;
}

std::vector<std::string> scannedTokens(const std::string& text) {
  std::vector<std::string> out;
  for (const auto& t : scanTokens(text)) out.push_back(describe(*t));
  return out;
}

void expectSameTokens(const std::string& text, const std::string& what) {
  std::vector<std::string> expected = antlrTokens(text), actual = scannedTokens(text);
  std::size_t n = std::min(expected.size(), actual.size());
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_EQ(expected[i], actual[i]) << "token " << i << " of " << what;
  }
  ASSERT_EQ(expected.size(), actual.size()) << what;
}

TEST(TokenScanner, AgreesWithTheGrammarOnEveryTaskFile) {
  namespace fs = std::filesystem;
  std::size_t files = 0;
  for (const char* dir : {"examples", "stdlib", "tests"}) {
    for (const auto& entry : fs::recursive_directory_iterator(fs::path(CANOPY_SOURCE_DIR) / dir)) {
      if (entry.path().extension() != ".task") continue;
      std::ifstream in(entry.path(), std::ios::binary);
      std::string text((std::istreambuf_iterator<char>(in)), {});
      expectSameTokens(text, entry.path().string());
      ++files;
    }
  }
  EXPECT_GT(files, 10u);
}

TEST(TokenScanner, AgreesOnEdgeCases) {
  for (const char* text : {
           "",
           "1",
           "1.5",
           "1.",
           "1.e3",
           "1e3",
           "1e",
           "1e+",
           "1.5e-3",
           "1_000",
           "1__0",
           "1_",
           "2ms",
           "2msx",
           "2m",
           "2min",
           "2mi",
           "1.5s",
           "1.5h",
           "5sec",
           "3us",
           "1.5e3s",
           "\"a\\\"b\"",
           "\"open",
           "\"a\\",
           "\"a\\\nb\"",
           "\"caf\xc3\xa9\"",
           "\xc3\xa9",
           "//x\n///d\n////e",
           "/* a */",
           "/**/",
           "/*/",
           "/* * / */ x",
           "/* never",
           "->=<=>=!==&&||!&|",
           "a.b",
           "x-1",
           "-x",
           "robot type",
           "sequence1",
           "_a",
           "#",
           "\t\f\r\n",
           "a\r\nb",
       }) {
    expectSameTokens(text, std::string("`") + text + "`");
  }
}

TEST(TokenScanner, AgreesOnRandomInput) {
  // Characters chosen to exercise every rule's boundaries.
  const std::vector<std::string> alphabet = {
      "a", "s",        "m",    "i",  "n",   "u",  "h",  "e",  "E",   "_",   "0",
      "1", "9",        ".",    "+",  "-",   "*",  "/",  "\"", "\\",  "\n",  "\r",
      " ", "=",        "<",    ">",  "!",   "&",  "|",  "(",  ")",   "{",   ";",
      "#", "\xc3\xa9", "tree", "ms", "min", "//", "/*", "*/", "///", "1.5", "1e3",
  };
  std::mt19937 rng(20261213);
  std::uniform_int_distribution<std::size_t> pick(0, alphabet.size() - 1), length(0, 40);
  for (int i = 0; i < 20'000; ++i) {
    std::string text;
    for (std::size_t n = length(rng); n > 0; --n) text += alphabet[pick(rng)];
    expectSameTokens(text, "random input `" + text + "` (case " + std::to_string(i) + ")");
  }
}

TEST(TokenScanner, StopsWhenTheFilterSaysSo) {
  std::size_t seen = 0;
  auto tokens = scanTokens("a b c d e", [&](const antlr4::Token&) { return ++seen < 3; });
  ASSERT_EQ(tokens.size(), 4u);
  EXPECT_EQ(tokens.back()->getType(), antlr4::Token::EOF);
}

}  // namespace
}  // namespace canopy::parse

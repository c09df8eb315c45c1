// Every diagnostic code is documented in docs/diagnostics.md with an example,
// and every example produces exactly its code.

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "canopy/compiler/compilation.h"

namespace canopy {
namespace {

struct Example {
  std::string code;
  std::string source;
};

/// `\xNN` in a ```task-bytes block stands for the byte NN.
std::string decodeBytes(const std::string& text) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text.compare(i, 2, "\\x") == 0 && i + 3 < text.size()) {
      out += static_cast<char>(std::stoi(text.substr(i + 2, 2), nullptr, 16));
      i += 3;
    } else {
      out += text[i];
    }
  }
  return out;
}

std::map<std::string, Example> readExamples() {
  std::ifstream in(CANOPY_DIAGNOSTICS_DOC);
  EXPECT_TRUE(in) << "cannot read " << CANOPY_DIAGNOSTICS_DOC;
  std::map<std::string, Example> out;
  std::string line, section, block;
  bool in_block = false, bytes = false, long_line = false;
  while (std::getline(in, line)) {
    if (!in_block && line.rfind("## ", 0) == 0) {
      section = line.substr(3, line.find(':') - 3);
    } else if (!in_block && line.rfind("```task", 0) == 0 && !section.empty()) {
      in_block = true;
      bytes = line == "```task-bytes";
      long_line = line == "```task-long-line";
      block.clear();
    } else if (in_block && line == "```") {
      in_block = false;
      EXPECT_FALSE(out.count(section)) << section << " has two examples";
      // A ```task-long-line block stands for one line of 70,000 spaces.
      out[section] = {section, long_line ? std::string(70'000, ' ') + "\n"
                               : bytes   ? decodeBytes(block)
                                         : block};
      section.clear();
    } else if (in_block) {
      block += line + "\n";
    }
  }
  return out;
}

TEST(Diagnostics, EveryCodeIsDocumentedWithAnExample) {
  std::map<std::string, Example> examples = readExamples();
  std::set<std::string> codes;
  for (DiagCode c : allDiagCodes()) {
    codes.insert(info(c).code);
    EXPECT_TRUE(examples.count(info(c).code))
        << info(c).code << " (" << info(c).summary << ") has no example in docs/diagnostics.md";
  }
  for (auto& [code, _] : examples) {
    EXPECT_TRUE(codes.count(code)) << "docs/diagnostics.md documents unknown code " << code;
  }
}

TEST(Diagnostics, EveryExampleProducesExactlyItsCode) {
  for (auto& [code, example] : readExamples()) {
    Compilation c;
    c.parseText(std::string(::testing::TempDir()) + "example.task", example.source);
    c.check();
    std::set<std::string> reported;
    for (const Diagnostic& d : c.diags().sorted()) reported.insert(info(d.code).code);
    std::ostringstream text;
    c.diags().printText(text, {});
    EXPECT_EQ(reported, std::set<std::string>{code}) << "the example for " << code << " reports:\n"
                                                     << text.str();
  }
}

TEST(Diagnostics, CodesAreUniqueAndWellFormed) {
  std::set<std::string> seen;
  for (DiagCode c : allDiagCodes()) {
    std::string code = info(c).code;
    EXPECT_TRUE(seen.insert(code).second) << code << " appears twice";
    ASSERT_EQ(code.size(), 5u);
    EXPECT_EQ(code[0], info(c).severity == Severity::Error ? 'E' : 'W') << code;
  }
}

}  // namespace
}  // namespace canopy

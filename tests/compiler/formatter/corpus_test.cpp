// Every .task file under examples/, stdlib/std/ and tests/ that parses:
// formatting it keeps its AST and comments, and formatting again is a no-op.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "format_helpers.h"

namespace canopy::testing {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> corpus() {
  std::vector<std::string> files;
  for (const char* dir : {"examples", "stdlib/std", "tests"}) {
    fs::path root = fs::path(CANOPY_SOURCE_DIR) / dir;
    if (!fs::exists(root)) continue;
    for (const auto& entry : fs::recursive_directory_iterator(root)) {
      if (entry.is_regular_file() && entry.path().extension() == ".task") {
        files.push_back(fs::relative(entry.path(), CANOPY_SOURCE_DIR).string());
      }
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string slurp(const std::string& relative) {
  std::ifstream in(fs::path(CANOPY_SOURCE_DIR) / relative, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

class Corpus : public ::testing::TestWithParam<std::string> {};

TEST_P(Corpus, FormatKeepsMeaningAndCommentsAndIsIdempotent) {
  Parsed original(GetParam(), slurp(GetParam()));
  // A golden error test's input (NAME.task beside its expected NAME.status) may be meant not to
  // parse: it has nothing to format. Any other file that does not parse is a failure.
  if (!original.ok()) {
    const fs::path status = (fs::path(CANOPY_SOURCE_DIR) / GetParam()).replace_extension(".status");
    ASSERT_TRUE(fs::exists(status))
        << GetParam() << " does not parse and is no golden error test:\n"
        << original.errors();
    return;
  }

  std::string once = formatModule(*original.module);
  Parsed formatted(GetParam(), once);
  ASSERT_TRUE(formatted.ok()) << "formatted text does not parse:\n"
                              << formatted.errors() << "\n--- text:\n"
                              << once;
  EXPECT_EQ(original.outline(), formatted.outline());
  EXPECT_EQ(commentTexts(*original.module), commentTexts(*formatted.module));
  EXPECT_EQ(once, formatModule(*formatted.module));
}

// The examples and the standard library must be in the corpus, or the
// glob silently tests nothing.
TEST(CorpusFiles, IncludeExamplesAndStdlib) {
  std::vector<std::string> files = corpus();
  auto has = [&](const std::string& f) {
    return std::find(files.begin(), files.end(), f) != files.end();
  };
  EXPECT_TRUE(has("examples/patrol/patrol.task"));
  EXPECT_TRUE(has("stdlib/std/core.task"));
  EXPECT_TRUE(has("stdlib/std/nav.task"));
}

std::string testName(const ::testing::TestParamInfo<std::string>& info) {
  std::string name;
  for (char c : info.param) name += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return name;
}

INSTANTIATE_TEST_SUITE_P(Files, Corpus, ::testing::ValuesIn(corpus()), testName);

}  // namespace
}  // namespace canopy::testing

#include "canopy/compiler/syntax/source.h"

#include <gtest/gtest.h>

namespace canopy {
namespace {

TEST(Utf8, AcceptsValidText) {
  SourcePos at;
  EXPECT_TRUE(validateUtf8("plain ascii\n", at));
  EXPECT_TRUE(validateUtf8("caf\xc3\xa9 \xe2\x86\x92 \xf0\x9f\xa4\x96", at));
}

TEST(Utf8, ReportsTheFirstBadByte) {
  struct Case {
    std::string text;
    SourcePos where;
  } cases[] = {
      {"ab\x80", {1, 3}},            // stray continuation byte
      {"x\n\xc0\xaf", {2, 1}},       // overlong '/'
      {"\xed\xa0\x80", {1, 1}},      // surrogate U+D800
      {"ok\xe2\x86", {1, 3}},        // truncated at end of input
      {"\xf4\x90\x80\x80", {1, 1}},  // past U+10FFFF
      {"\xc3\xa9\xff", {1, 2}},      // columns count code points
  };
  for (const Case& c : cases) {
    SourcePos at;
    EXPECT_FALSE(validateUtf8(c.text, at)) << c.text;
    EXPECT_EQ(at, c.where) << c.text;
  }
}

TEST(SourceFile, SplitsLinesWithoutTerminators) {
  SourceFile f(0, "a.task", "one\r\ntwo\n\nfour");
  EXPECT_EQ(f.lineCount(), 4u);
  EXPECT_EQ(f.line(1), "one");
  EXPECT_EQ(f.line(2), "two");
  EXPECT_EQ(f.line(3), "");
  EXPECT_EQ(f.line(4), "four");
  EXPECT_EQ(f.line(5), "");
}

TEST(ReadFile, RejectsDirectoriesAndMissingFiles) {
  std::string text, error;
  EXPECT_FALSE(readFile("/", text, error));
  EXPECT_EQ(error, "is a directory");
  EXPECT_FALSE(readFile("/no/such/file.task", text, error));
  EXPECT_NE(error.find("No such file"), std::string::npos);
}

}  // namespace
}  // namespace canopy

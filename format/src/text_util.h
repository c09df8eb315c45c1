#pragma once

/// Shared lexical helpers of the tree format, the expression assembler and TreeBuilder.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "canopy/format/value.h"

namespace canopy::format::detail {

/// Shortest text that reads back as the same double, always recognisable as a float
/// ("1.0", "0.2", "1e+20", "inf", "-inf", "nan").
std::string formatDouble(double value);
void appendQuoted(std::string& out, std::string_view text);
/// Literal syntax: true 42 0.5 "text" 100ms (1, 2, 0.5) [1, 2] [:int] (an empty array).
std::string formatValue(const Value& value);

/// a == b for the short words of a tree file (mnemonics, slot names), compared in line: a call
/// to memcmp per word showed in the load profile.
inline bool sameWord(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i] != b[i]) return false;
  }
  return true;
}

/// The characters that end a Scanner::word(): = ; , ( ) [ ] " and blanks.
inline constexpr auto kWordStops = [] {
  std::array<bool, 256> t{};
  for (const char c : std::string_view("=;,()[]\" \t")) t[static_cast<unsigned char>(c)] = true;
  return t;
}();

/// A cursor over one line of text. Errors throw SpecError with a message (no position: the
/// caller knows the line).
class Scanner {
 public:
  explicit Scanner(std::string_view text) : text_(text) {}

  void skipSpaces() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t')) ++pos_;
  }
  bool atEnd() {
    skipSpaces();
    return pos_ >= text_.size();
  }
  char peek() {
    skipSpaces();
    return pos_ < text_.size() ? text_[pos_] : '\0';
  }
  bool consume(char c);
  void expect(char c);
  /// A run of characters up to whitespace or one of = ; , ( ) [ ] " (inline: the tree reader
  /// calls it for every word of a file).
  std::string_view word() {
    skipSpaces();
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !kWordStops[static_cast<unsigned char>(text_[pos_])]) ++pos_;
    return text_.substr(start, pos_ - start);
  }
  /// A run of characters up to whitespace or one of `stops`.
  std::string_view word(std::string_view stops);
  std::string quoted();
  /// A literal; `expected` lets "[]"-style and int-for-float literals take the right type.
  Value literal(std::optional<ValueType> expected = std::nullopt);
  std::string_view rest() const { return text_.substr(pos_); }
  /// A plain decimal integer (`42`, `-7`) or float (`0.5`, `1e+20`) token, read without
  /// building a Value (the assembler's hot path); false, and nothing consumed, otherwise.
  bool plainInteger(std::int64_t& out);
  bool plainFloat(double& out);

 private:
  template <class Number>
  bool plainNumber(Number& out);
  Value scalar(std::optional<ValueType> expected);
  Value number(std::string_view token, std::optional<ValueType> expected);
  double floating();

  std::string_view text_;
  std::size_t pos_ = 0;
};

}  // namespace canopy::format::detail

#pragma once

/// Shared lexical helpers of the tree format, the expression assembler and TreeBuilder.

#include <optional>
#include <string>
#include <string_view>

#include "canopy/runtime/value.h"

namespace canopy::runtime::detail {

/// Shortest text that reads back as the same double, always recognisable as a float
/// ("1.0", "0.2", "1e+20", "inf", "-inf", "nan").
std::string formatDouble(double value);
/// Largest exact unit: "1500us", "2s", "0ns".
std::string formatDuration(Duration value);
void appendQuoted(std::string& out, std::string_view text);
/// Literal syntax: true 42 0.5 "text" 100ms (1, 2, 0.5) [1, 2] [:int] (an empty array).
std::string formatValue(const Value& value);

/// A cursor over one line of text. Errors throw SpecError with a message (no position: the
/// caller knows the line).
class Scanner {
 public:
  explicit Scanner(std::string_view text) : text_(text) {}

  void skipSpaces();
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
  /// A run of characters up to whitespace or one of = ; , ( ) [ ] "
  std::string_view word();
  /// A run of characters up to whitespace or one of `stops`.
  std::string_view word(std::string_view stops);
  std::string quoted();
  /// A literal; `expected` lets "[]"-style and int-for-float literals take the right type.
  Value literal(std::optional<ValueType> expected = std::nullopt);
  std::string_view rest() const { return text_.substr(pos_); }

 private:
  Value scalar(std::optional<ValueType> expected);
  Value number(std::string_view token, std::optional<ValueType> expected);
  double floating();

  std::string_view text_;
  std::size_t pos_ = 0;
};

}  // namespace canopy::runtime::detail

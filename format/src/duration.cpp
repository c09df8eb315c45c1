#include "canopy/format/duration.h"

#include <fmt/format.h>

#include <limits>
#include <numeric>

namespace canopy::format {
namespace {

using U64 = std::uint64_t;

/// The longest fraction that is read: more digits (after trailing zeros are dropped) cannot be
/// a whole number of nanoseconds of any unit, and would not fit in 64 bits.
constexpr std::size_t kMaxFractionDigits = 18;

bool isDigit(char c) {
  return c >= '0' && c <= '9';
}

/// digits ("_" digits)* from `i`: appends the digits to `out`, returns the end, or `i` when
/// there is no digit at `i` or an underscore is not between two digits.
std::size_t scanDigits(std::string_view text, std::size_t i, std::string& out) {
  const std::size_t start = i;
  while (i < text.size()) {
    if (isDigit(text[i])) {
      out += text[i++];
    } else if (text[i] == '_' && i > start && isDigit(text[i - 1]) && i + 1 < text.size() &&
               isDigit(text[i + 1])) {
      ++i;
    } else {
      break;
    }
  }
  return i;
}

DurationParse refuse(std::string_view text, DurationSyntax syntax, DurationProblem problem) {
  DurationParse out;
  out.problem = problem;
  switch (problem) {
    case DurationProblem::Syntax:
      out.error = fmt::format(
          "`{}` is not a duration (a number and one of the units ns, us, ms, s, min, h: "
          "250ms, 1.5s, 2min{})",
          text, syntax == DurationSyntax::Option ? "; a bare number is seconds" : "");
      break;
    case DurationProblem::OutOfRange:
      out.error = fmt::format("duration `{}` is out of range (at most about 292 years)", text);
      break;
    case DurationProblem::FinerThanANanosecond:
      out.error = fmt::format("duration `{}` is not a whole number of nanoseconds", text);
      break;
  }
  return out;
}

std::optional<U64> unitScale(std::string_view unit) {
  for (const DurationUnit& u : kDurationUnits) {
    if (u.suffix == unit) return static_cast<U64>(u.nanoseconds);
  }
  return std::nullopt;
}

}  // namespace

DurationParse parseDuration(std::string_view text, DurationSyntax syntax) {
  const bool option = syntax == DurationSyntax::Option;
  const bool negative = !text.empty() && text[0] == '-';
  if (negative && option) {
    DurationParse out;
    out.error = fmt::format("`{}` is negative (an option's time is 0 or more)", text);
    return out;
  }
  std::size_t i = negative ? 1 : 0;
  std::string whole, fraction;
  i = scanDigits(text, i, whole);
  if (whole.empty()) return refuse(text, syntax, DurationProblem::Syntax);
  if (i < text.size() && text[i] == '.') {
    const std::size_t end = scanDigits(text, i + 1, fraction);
    if (fraction.empty()) return refuse(text, syntax, DurationProblem::Syntax);
    i = end;
  }
  const std::string_view unit = text.substr(i);
  std::optional<U64> scale = unitScale(unit);
  if (unit.empty() && option) scale = 1'000'000'000;
  if (!scale) return refuse(text, syntax, DurationProblem::Syntax);

  U64 ns = 0;
  for (const char c : whole) {
    if (__builtin_mul_overflow(ns, U64{10}, &ns) ||
        __builtin_add_overflow(ns, static_cast<U64>(c - '0'), &ns)) {
      return refuse(text, syntax, DurationProblem::OutOfRange);
    }
  }
  if (__builtin_mul_overflow(ns, *scale, &ns))
    return refuse(text, syntax, DurationProblem::OutOfRange);

  while (!fraction.empty() && fraction.back() == '0') fraction.pop_back();
  if (fraction.size() > kMaxFractionDigits) {
    return refuse(text, syntax, DurationProblem::FinerThanANanosecond);
  }
  if (!fraction.empty()) {
    // fraction / 10^digits of a unit, exactly: (fraction * scale) / 10^digits with no remainder.
    U64 numerator = 0, denominator = 1;
    for (const char c : fraction) {
      numerator = numerator * 10 + static_cast<U64>(c - '0');
      denominator *= 10;
    }
    // numerator < 10^18 and scale <= 3.6e12 may overflow 64 bits: divide out common factors.
    const U64 common = std::gcd(numerator, denominator);
    numerator /= common;
    denominator /= common;
    const U64 scale_common = std::gcd(*scale, denominator);
    const U64 reduced_scale = *scale / scale_common;
    denominator /= scale_common;
    if (denominator != 1) return refuse(text, syntax, DurationProblem::FinerThanANanosecond);
    U64 part = 0;
    if (__builtin_mul_overflow(numerator, reduced_scale, &part) ||
        __builtin_add_overflow(ns, part, &ns)) {
      return refuse(text, syntax, DurationProblem::OutOfRange);
    }
  }

  constexpr U64 kMax = static_cast<U64>(std::numeric_limits<std::int64_t>::max());
  if (ns > kMax + (negative ? 1 : 0)) return refuse(text, syntax, DurationProblem::OutOfRange);
  DurationParse out;
  // Negating in unsigned arithmetic reaches INT64_MIN without signed overflow.
  out.value = Duration{static_cast<std::int64_t>(negative ? U64{0} - ns : ns)};
  return out;
}

std::string formatDuration(Duration value) {
  const std::int64_t ns = value.count();
  for (const DurationUnit& u : {kDurationUnits[3], kDurationUnits[2], kDurationUnits[1]}) {
    if (ns != 0 && ns % u.nanoseconds == 0)
      return fmt::format("{}{}", ns / u.nanoseconds, u.suffix);
  }
  return fmt::format("{}ns", ns);
}

}  // namespace canopy::format

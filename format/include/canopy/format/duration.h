#pragma once

/// Durations as text: the one syntax of a `.task` duration literal, a tree file's duration
/// value and every command-line option that takes a time (`canopy-agent --tick`, `--lease`,
/// `canopy trace --at`, `canopy sim --duration`, the agent's config file).
///
///   duration = ["-"] digits ["." digits] unit
///   digits   = [0-9]+ ("_" [0-9]+)*
///   unit     = "ns" | "us" | "ms" | "s" | "min" | "h"
///
/// The value is exact: `1.5min` is 90 s, `0.25us` is 250 ns, and a text whose value is not a
/// whole number of nanoseconds (`1.5ns`) or does not fit in 64 bits of nanoseconds (about 292
/// years) is refused, never rounded or wrapped. An option's time is not negative, and a bare
/// number there is seconds (`--tick 0.05`); in a program or a tree file it is a number.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "canopy/format/value.h"

namespace canopy::format {

struct DurationUnit {
  std::string_view suffix;
  std::int64_t nanoseconds;
};

/// Every unit a duration may take, smallest first.
inline constexpr std::array<DurationUnit, 6> kDurationUnits = {{{"ns", 1},
                                                                {"us", 1'000},
                                                                {"ms", 1'000'000},
                                                                {"s", 1'000'000'000},
                                                                {"min", 60'000'000'000},
                                                                {"h", 3'600'000'000'000}}};

/// Where the text comes from.
enum class DurationSyntax : std::uint8_t {
  Literal,  ///< A program's or a tree file's value: a unit is required, `-5ms` is one.
  Option,   ///< A command-line option or the agent's config file: `0.05` is 50 ms, no sign.
};

enum class DurationProblem : std::uint8_t {
  Syntax,                ///< Not a number and a unit.
  OutOfRange,            ///< More nanoseconds than 64 bits hold.
  FinerThanANanosecond,  ///< `1.5ns`; `0.1us` is fine (100 ns).
};

/// A parsed duration, or why the text is none.
struct DurationParse {
  std::optional<Duration> value;
  DurationProblem problem = DurationProblem::Syntax;  ///< When there is no value.
  std::string error;  ///< When there is no value: a sentence naming the text.

  explicit operator bool() const { return value.has_value(); }
};

DurationParse parseDuration(std::string_view text, DurationSyntax syntax = DurationSyntax::Literal);

/// The largest of s, ms, us and ns that holds the value exactly: "2s", "1500us", "-5ms", "0ns".
/// The text reads back through parseDuration as the same value.
std::string formatDuration(Duration value);

}  // namespace canopy::format

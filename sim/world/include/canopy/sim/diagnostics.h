#pragma once

/// Diagnostics of the simulator's input files (scenarios checked against their world), in the
/// compiler's layout (docs/diagnostics.md), so a scenario reads like a program:
///
///     s.yaml:2:39: error[S0001]: unknown robot `r9`
///      2 |   - { at: 60, type: power_off, robot: r9 }
///        |                                       ^~
///     note: did you mean `r1`?
///
/// canopy::sim may not depend on the compiler, so this is the sim's own small renderer: no
/// colour, no JSON, one line per snippet. Codes are listed in docs/simulator.md (S...) and
/// docs/testing.md (T..., `canopy test`'s files); "did you mean" is format/spelling.h's.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace canopy::sim {

/// A position in a text file, 1-based; line 0: none.
struct SourceMark {
  int line = 0;
  int column = 0;
};

enum class Severity : std::uint8_t { Warning, Error };

struct DiagnosticNote {
  std::string file;  ///< Empty: a note without a position.
  SourceMark mark;
  std::size_t width = 1;  ///< Columns under the caret.
  std::string source_line;
  std::string message;
};

struct Diagnostic {
  Severity severity = Severity::Error;
  std::string code;  ///< "S0001"
  std::string file;
  SourceMark mark;
  std::size_t width = 1;    ///< Columns under the caret.
  std::string source_line;  ///< The text of `mark.line`; empty: no snippet.
  std::string message;
  std::vector<DiagnosticNote> notes;
};

/// Sorted by file and position, then code and message (as the compiler sorts), without
/// duplicates.
std::vector<Diagnostic> sortDiagnostics(std::vector<Diagnostic> diagnostics);
std::size_t errorCount(const std::vector<Diagnostic>& diagnostics);

/// Every diagnostic with its snippet and notes, then "2 errors generated." (and warnings).
std::string renderDiagnostics(const std::vector<Diagnostic>& diagnostics);

/// One diagnostic with its snippet and notes.
std::string renderDiagnostic(const Diagnostic& diagnostic);

/// Thrown with every error found (and the warnings found with them); what() is the rendered
/// text, so a caller that only prints what() still shows everything.
class DiagnosticError : public std::runtime_error {
 public:
  explicit DiagnosticError(std::vector<Diagnostic> diagnostics);
  const std::vector<Diagnostic>& diagnostics() const { return diagnostics_; }

 private:
  std::vector<Diagnostic> diagnostics_;
};

}  // namespace canopy::sim

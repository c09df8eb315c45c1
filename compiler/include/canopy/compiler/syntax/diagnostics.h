#pragma once
/// Diagnostics: catalogued codes, collected during a run, then printed sorted
/// by position and without duplicates, rustc/clang style:
///
///     patrol.task:12:5: error[E0100]: unknown name `Navgate`
///        12 |     r1.Navgate(goal = g);
///           |        ^~~~~~~
///     patrol.task:3:6: note: did you mean `Navigate`?
///
/// or as JSON for editors. Passes report through a DiagnosticEngine and keep
/// going; the pipeline stops at a stage boundary if any error was reported.

#include <fmt/format.h>

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "canopy/compiler/syntax/source.h"
#include "canopy/format/spelling.h"

namespace canopy {

enum class Severity : std::uint8_t { Note, Warning, Error };

enum class DiagCode : std::uint16_t {
#define DIAG(code, severity, summary) code,
#include "canopy/compiler/syntax/diagnostic_codes.def"
#undef DIAG
};

struct DiagInfo {
  const char* code;
  Severity severity;
  const char* summary;
};
const DiagInfo& info(DiagCode code);
const std::vector<DiagCode>& allDiagCodes();

struct DiagNote {
  SourceRange range;  ///< may be invalid for a note without a position
  std::string message;
};

struct Diagnostic {
  DiagCode code;
  Severity severity;
  SourceRange range;
  std::string message;
  std::vector<DiagNote> notes;
};

class DiagnosticEngine {
 public:
  explicit DiagnosticEngine(const SourceManager& sources) : sources_(sources) {}

  /// Reports `code` at `range`; returns the diagnostic so notes can be added.
  Diagnostic& report(DiagCode code, SourceRange range, std::string message);

  template <typename... Args>
  Diagnostic& report(DiagCode code, SourceRange range, fmt::format_string<Args...> f,
                     Args&&... args) {
    return report(code, range, fmt::format(f, std::forward<Args>(args)...));
  }

  std::size_t errorCount() const;
  std::size_t warningCount() const;
  bool hasErrors() const { return errorCount() > 0; }
  /// The diagnostics sorted by position, without duplicates.
  std::vector<Diagnostic> sorted() const;

  struct RenderOptions {
    bool color = false;
    /// Long lines are cut to this many columns around the caret.
    std::uint32_t max_line_width = 120;
  };
  void printText(std::ostream& out, const RenderOptions& options) const;
  void printJson(std::ostream& out) const;

 private:
  const SourceManager& sources_;
  std::vector<Diagnostic> diags_;
};

/// "Did you mean" (format/spelling.h: one rule for every part).
using format::closestMatch;

}  // namespace canopy

#include "canopy/sim/diagnostics.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <tuple>

namespace canopy::sim {

namespace {

const char* severityName(Severity s) {
  return s == Severity::Warning ? "warning" : "error";
}

/// The source line and a `^~~~` of `width` columns under column `column`.
void printSnippet(std::string& out, int line, int column, std::size_t width,
                  const std::string& text) {
  if (line <= 0 || text.empty()) return;
  const std::string number = std::to_string(line);
  out += fmt::format(" {} | {}\n", number, text);
  std::string pad;
  const auto first = static_cast<std::size_t>(std::max(column, 1) - 1);
  for (std::size_t i = 0; i < first && i < text.size(); ++i) pad += text[i] == '\t' ? '\t' : ' ';
  out += fmt::format(" {} | {}^{}\n", std::string(number.size(), ' '), pad,
                     std::string(std::max<std::size_t>(width, 1) - 1, '~'));
}

std::string location(const std::string& file, const SourceMark& mark) {
  if (file.empty()) return "";
  if (mark.line <= 0) return file + ": ";
  return fmt::format("{}:{}:{}: ", file, mark.line, mark.column);
}

auto sortKey(const Diagnostic& d) {
  return std::tie(d.file, d.mark.line, d.mark.column, d.code, d.message);
}

}  // namespace

std::vector<Diagnostic> sortDiagnostics(std::vector<Diagnostic> diagnostics) {
  std::stable_sort(
      diagnostics.begin(), diagnostics.end(),
      [](const Diagnostic& a, const Diagnostic& b) { return sortKey(a) < sortKey(b); });
  diagnostics.erase(std::unique(diagnostics.begin(), diagnostics.end(),
                                [](const Diagnostic& a, const Diagnostic& b) {
                                  return sortKey(a) == sortKey(b);
                                }),
                    diagnostics.end());
  return diagnostics;
}

std::size_t errorCount(const std::vector<Diagnostic>& diagnostics) {
  return static_cast<std::size_t>(
      std::count_if(diagnostics.begin(), diagnostics.end(),
                    [](const Diagnostic& d) { return d.severity == Severity::Error; }));
}

std::string renderDiagnostic(const Diagnostic& d) {
  std::string out = fmt::format("{}{}[{}]: {}\n", location(d.file, d.mark),
                                severityName(d.severity), d.code, d.message);
  printSnippet(out, d.mark.line, d.mark.column, d.width, d.source_line);
  for (const DiagnosticNote& n : d.notes) {
    out += fmt::format("{}note: {}\n", location(n.file, n.mark), n.message);
    printSnippet(out, n.mark.line, n.mark.column, n.width, n.source_line);
  }
  return out;
}

std::string renderDiagnostics(const std::vector<Diagnostic>& diagnostics) {
  std::string out;
  for (const Diagnostic& d : diagnostics) out += renderDiagnostic(d);
  const std::size_t errors = errorCount(diagnostics);
  const std::size_t warnings = diagnostics.size() - errors;
  const auto plural = [](std::size_t n, const char* word) {
    return fmt::format("{} {}{}", n, word, n == 1 ? "" : "s");
  };
  if (errors > 0 && warnings > 0) {
    out +=
        fmt::format("{} and {} generated.\n", plural(errors, "error"), plural(warnings, "warning"));
  } else if (errors > 0) {
    out += plural(errors, "error") + " generated.\n";
  } else if (warnings > 0) {
    out += plural(warnings, "warning") + " generated.\n";
  }
  return out;
}

DiagnosticError::DiagnosticError(std::vector<Diagnostic> diagnostics)
    : std::runtime_error(renderDiagnostics(diagnostics)), diagnostics_(std::move(diagnostics)) {}

}  // namespace canopy::sim

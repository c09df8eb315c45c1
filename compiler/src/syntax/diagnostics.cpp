#include "canopy/compiler/syntax/diagnostics.h"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <ostream>
#include <tuple>

namespace canopy {

namespace {

constexpr DiagInfo kInfos[] = {
#define DIAG(code, severity, summary) {#code, Severity::severity, summary},
#include "canopy/compiler/syntax/diagnostic_codes.def"
#undef DIAG
};

const char* severityName(Severity s) {
  switch (s) {
    case Severity::Error:
      return "error";
    case Severity::Warning:
      return "warning";
    case Severity::Note:
      return "note";
  }
  return "error";
}

struct Style {
  bool color;
  const char* on(const char* code) const { return color ? code : ""; }
  const char* off() const { return color ? "\x1b[0m" : ""; }
};

const char* severityColor(Severity s) {
  switch (s) {
    case Severity::Error:
      return "\x1b[1;31m";
    case Severity::Warning:
      return "\x1b[1;35m";
    case Severity::Note:
      return "\x1b[1;36m";
  }
  return "";
}

/// Byte offsets of each code point in `line`, plus one past the end.
std::vector<std::size_t> codePointOffsets(std::string_view line) {
  std::vector<std::size_t> offsets;
  offsets.reserve(line.size() + 1);
  for (std::size_t i = 0; i < line.size(); ++i) {
    if ((static_cast<unsigned char>(line[i]) & 0xC0) != 0x80) offsets.push_back(i);
  }
  offsets.push_back(line.size());
  return offsets;
}

/// Prints the source line of `range` with a `^~~~` under it. Lines longer
/// than the width are cut to a window around the caret.
void printSnippet(std::ostream& out, const SourceManager& sources, const SourceRange& range,
                  const Style& style, const char* caret_color, std::uint32_t max_width) {
  if (!range.valid() || range.file >= sources.size()) return;
  const SourceFile& file = sources.file(range.file);
  std::string_view line = file.line(range.begin.line);
  std::vector<std::size_t> cps = codePointOffsets(line);
  std::size_t count = cps.size() - 1;
  std::size_t first = std::min<std::size_t>(range.begin.column - 1, count);
  std::size_t last = range.end.line == range.begin.line && range.end.column > range.begin.column
                         ? std::min<std::size_t>(range.end.column - 1, count)
                         : count;
  if (last <= first) last = first + 1;

  std::size_t win_begin = 0, win_end = count;
  if (count > max_width) {
    win_begin = first > max_width / 3 ? first - max_width / 3 : 0;
    win_end = std::min(count, win_begin + max_width);
    last = std::min(last, win_end + 1);
  }
  auto slice = [&](std::size_t a, std::size_t b) {
    return line.substr(cps[a], cps[std::min(b, count)] - cps[a]);
  };
  std::string line_no = std::to_string(range.begin.line);
  std::string gutter(line_no.size(), ' ');
  out << style.on("\x1b[1;34m") << ' ' << line_no << " | " << style.off();
  if (win_begin > 0) out << "...";
  out << slice(win_begin, win_end);
  if (win_end < count) out << "...";
  out << '\n';
  out << style.on("\x1b[1;34m") << ' ' << gutter << " | " << style.off();
  std::string pad = win_begin > 0 ? "   " : "";
  for (std::size_t i = win_begin; i < first; ++i) pad += line[cps[i]] == '\t' ? '\t' : ' ';
  out << pad << style.on(caret_color) << '^' << std::string(last - first - 1, '~') << style.off()
      << '\n';
}

void printLocation(std::ostream& out, const SourceManager& sources, const SourceRange& range) {
  if (!range.valid() || range.file >= sources.size()) return;
  out << sources.file(range.file).path() << ':' << range.begin.line << ':' << range.begin.column
      << ": ";
}

}  // namespace

const DiagInfo& info(DiagCode code) {
  return kInfos[static_cast<std::size_t>(code)];
}

const std::vector<DiagCode>& allDiagCodes() {
  static const std::vector<DiagCode> kCodes = [] {
    std::vector<DiagCode> v;
    for (std::size_t i = 0; i < std::size(kInfos); ++i) v.push_back(static_cast<DiagCode>(i));
    return v;
  }();
  return kCodes;
}

Diagnostic& DiagnosticEngine::report(DiagCode code, SourceRange range, std::string message) {
  diags_.push_back(Diagnostic{code, info(code).severity, range, std::move(message), {}});
  return diags_.back();
}

std::size_t DiagnosticEngine::errorCount() const {
  return static_cast<std::size_t>(
      std::count_if(diags_.begin(), diags_.end(),
                    [](const Diagnostic& d) { return d.severity == Severity::Error; }));
}

std::size_t DiagnosticEngine::warningCount() const {
  return static_cast<std::size_t>(
      std::count_if(diags_.begin(), diags_.end(),
                    [](const Diagnostic& d) { return d.severity == Severity::Warning; }));
}

std::vector<Diagnostic> DiagnosticEngine::sorted() const {
  std::vector<Diagnostic> out = diags_;
  auto key = [](const Diagnostic& d) {
    return std::tie(d.range.file, d.range.begin, d.range.end, d.code, d.message);
  };
  std::stable_sort(out.begin(), out.end(),
                   [&](const Diagnostic& a, const Diagnostic& b) { return key(a) < key(b); });
  out.erase(std::unique(out.begin(), out.end(),
                        [&](const Diagnostic& a, const Diagnostic& b) { return key(a) == key(b); }),
            out.end());
  return out;
}

void DiagnosticEngine::printText(std::ostream& out, const RenderOptions& options) const {
  Style style{options.color};
  for (const Diagnostic& d : sorted()) {
    const char* color = severityColor(d.severity);
    out << style.on("\x1b[1m");
    printLocation(out, sources_, d.range);
    out << style.off() << style.on(color) << severityName(d.severity) << '[' << info(d.code).code
        << "]: " << style.off() << style.on("\x1b[1m") << d.message << style.off() << '\n';
    printSnippet(out, sources_, d.range, style, color, options.max_line_width);
    for (const DiagNote& n : d.notes) {
      printLocation(out, sources_, n.range);
      out << style.on(severityColor(Severity::Note)) << "note: " << style.off() << n.message
          << '\n';
      printSnippet(out, sources_, n.range, style, severityColor(Severity::Note),
                   options.max_line_width);
    }
  }
  std::size_t errors = errorCount(), warnings = warningCount();
  if (errors + warnings > 0) {
    auto plural = [](std::size_t n, const char* word) {
      return std::to_string(n) + ' ' + word + (n == 1 ? "" : "s");
    };
    if (errors && warnings)
      out << plural(errors, "error") << " and " << plural(warnings, "warning") << " generated.\n";
    else if (errors)
      out << plural(errors, "error") << " generated.\n";
    else
      out << plural(warnings, "warning") << " generated.\n";
  }
}

void DiagnosticEngine::printJson(std::ostream& out) const {
  auto location = [&](const SourceRange& r) {
    nlohmann::ordered_json j;
    if (!r.valid() || r.file >= sources_.size()) return nlohmann::ordered_json();
    j["file"] = sources_.file(r.file).path();
    j["line"] = r.begin.line;
    j["column"] = r.begin.column;
    j["endLine"] = r.end.line;
    j["endColumn"] = r.end.column;
    return j;
  };
  nlohmann::ordered_json all = nlohmann::ordered_json::array();
  for (const Diagnostic& d : sorted()) {
    nlohmann::ordered_json j;
    j["severity"] = severityName(d.severity);
    j["code"] = info(d.code).code;
    j["message"] = d.message;
    j["range"] = location(d.range);
    nlohmann::ordered_json notes = nlohmann::ordered_json::array();
    for (const DiagNote& n : d.notes) {
      notes.push_back({{"message", n.message}, {"range", location(n.range)}});
    }
    j["notes"] = std::move(notes);
    all.push_back(std::move(j));
  }
  out << all.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
}

}  // namespace canopy

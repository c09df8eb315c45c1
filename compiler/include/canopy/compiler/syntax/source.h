#pragma once
/// Source files and positions. Every AST node and diagnostic points into a
/// SourceManager by (file, line, column); lines and columns are 1-based and
/// columns count Unicode code points, as an editor shows them.

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace canopy {

using FileId = std::uint32_t;
inline constexpr FileId kNoFile = UINT32_MAX;

struct SourcePos {
  std::uint32_t line = 0;    ///< 1-based; 0 means "no position"
  std::uint32_t column = 0;  ///< 1-based, in code points

  friend auto operator<=>(const SourcePos&, const SourcePos&) = default;
};

struct SourceRange {
  FileId file = kNoFile;
  SourcePos begin;
  SourcePos end;  ///< exclusive

  bool valid() const { return file != kNoFile && begin.line != 0; }
  friend auto operator<=>(const SourceRange&, const SourceRange&) = default;
};

/// Spans from the start of `a` to the end of `b` (same file).
SourceRange join(const SourceRange& a, const SourceRange& b);

class SourceFile {
 public:
  SourceFile(FileId id, std::string path, std::string text);

  FileId id() const { return id_; }
  const std::string& path() const { return path_; }
  const std::string& text() const { return text_; }
  std::uint32_t lineCount() const { return static_cast<std::uint32_t>(line_starts_.size()); }
  /// The text of a 1-based line, without its line terminator.
  std::string_view line(std::uint32_t line) const;

 private:
  FileId id_;
  std::string path_;
  std::string text_;
  std::vector<std::uint32_t> line_starts_;
};

/// Owns every file a compilation reads, so ranges stay valid to the end.
class SourceManager {
 public:
  FileId add(std::string path, std::string text);
  const SourceFile& file(FileId id) const { return *files_.at(id); }
  std::size_t size() const { return files_.size(); }

 private:
  std::vector<std::unique_ptr<SourceFile>> files_;
};

/// The largest source file canopy reads, and the longest line it parses.
/// Real programs are far below both; past them ANTLR's time and memory grow
/// out of proportion, so the input is refused up front instead (E0009).
inline constexpr std::size_t kMaxSourceBytes = std::size_t{16} << 20;
inline constexpr std::size_t kMaxLineBytes = std::size_t{64} << 10;

/// Reads a whole regular file of at most kMaxSourceBytes. Returns false and
/// sets `error` for a missing file, a directory, a device or pipe, an
/// unreadable or an over-large file.
bool readFile(const std::string& path, std::string& out, std::string& error);

/// Checks that `text` is valid UTF-8. On failure reports the position of the
/// first bad byte.
bool validateUtf8(std::string_view text, SourcePos& bad_at);

}  // namespace canopy

#include "TokenScanner.h"

#include <algorithm>
#include <string>

#include "CanopyLexer.h"

namespace canopy::parse {
namespace {

using grammar::CanopyLexer;

/// The grammar's keywords and punctuation, read from the generated lexer's
/// vocabulary so that the two lexers cannot drift apart.
struct Vocabulary {
  std::vector<std::pair<std::string, std::size_t>> keywords;     ///< sorted by spelling
  std::vector<std::pair<std::string, std::size_t>> punctuation;  ///< longest first

  static const Vocabulary& get() {
    static const Vocabulary kV = [] {
      Vocabulary out;
      antlr4::ANTLRInputStream empty(std::string{});
      CanopyLexer lexer(&empty);
      const antlr4::dfa::Vocabulary& vocab = lexer.getVocabulary();
      for (std::size_t type = 1; type <= vocab.getMaxTokenType(); ++type) {
        std::string literal = vocab.getLiteralName(type);
        if (literal.size() < 3 || literal.front() != '\'') continue;
        std::string text = literal.substr(1, literal.size() - 2);
        bool word = std::isalpha(static_cast<unsigned char>(text[0])) || text[0] == '_';
        (word ? out.keywords : out.punctuation).emplace_back(text, type);
      }
      std::sort(out.keywords.begin(), out.keywords.end());
      std::stable_sort(out.punctuation.begin(), out.punctuation.end(),
                       [](auto& a, auto& b) { return a.first.size() > b.first.size(); });
      return out;
    }();
    return kV;
  }

  std::size_t keyword(std::string_view word) const {
    auto it = std::lower_bound(keywords.begin(), keywords.end(), word,
                               [](const auto& k, std::string_view w) { return k.first < w; });
    return it != keywords.end() && it->first == word ? it->second : std::size_t{CanopyLexer::IDENT};
  }
};

/// A token that points into the source text instead of copying it: under
/// half the size of antlr4::CommonToken, and no allocation for its text.
class ScannedToken final : public antlr4::WritableToken {
 public:
  ScannedToken(std::size_t type, std::size_t channel, std::string_view text, std::size_t line,
               std::size_t column, std::size_t start, std::size_t stop)
      : text_(text),
        type_(static_cast<std::uint32_t>(type)),
        channel_(static_cast<std::uint32_t>(channel)),
        line_(static_cast<std::uint32_t>(line)),
        column_(static_cast<std::uint32_t>(column)),
        start_(static_cast<std::uint32_t>(start)),
        stop_(static_cast<std::uint32_t>(stop)) {}

  std::string getText() const override { return owned_ ? *owned_ : std::string(text_); }
  std::size_t getType() const override { return type_ == kEof ? antlr4::Token::EOF : type_; }
  std::size_t getLine() const override { return line_; }
  std::size_t getCharPositionInLine() const override { return column_; }
  std::size_t getChannel() const override { return channel_; }
  std::size_t getTokenIndex() const override { return index_; }
  std::size_t getStartIndex() const override { return start_; }
  std::size_t getStopIndex() const override { return stop_ == kEof ? std::size_t(-1) : stop_; }
  antlr4::TokenSource* getTokenSource() const override { return nullptr; }
  antlr4::CharStream* getInputStream() const override { return nullptr; }
  std::string toString() const override { return getText(); }

  void setText(const std::string& text) override { owned_ = std::make_unique<std::string>(text); }
  void setType(std::size_t type) override { type_ = static_cast<std::uint32_t>(type); }
  void setLine(std::size_t line) override { line_ = static_cast<std::uint32_t>(line); }
  void setCharPositionInLine(std::size_t pos) override {
    column_ = static_cast<std::uint32_t>(pos);
  }
  void setChannel(std::size_t channel) override { channel_ = static_cast<std::uint32_t>(channel); }
  void setTokenIndex(std::size_t index) override { index_ = static_cast<std::uint32_t>(index); }

 private:
  /// Token::EOF and "no stop index" are std::size_t(-1); stored as 32 bits.
  static constexpr std::uint32_t kEof = UINT32_MAX;

  std::string_view text_;
  std::unique_ptr<std::string> owned_;
  std::uint32_t type_, channel_, line_, column_, start_, stop_, index_ = 0;
};

bool isDigit(char c) {
  return c >= '0' && c <= '9';
}
bool isIdentStart(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
}
bool isIdentPart(char c) {
  return isIdentStart(c) || isDigit(c);
}

class Scanner {
 public:
  Scanner(std::string_view text, const TokenFilter& filter)
      : text_(text), vocab_(Vocabulary::get()), filter_(filter) {}

  std::vector<std::unique_ptr<antlr4::Token>> run() {
    while (pos_ < text_.size() && !stopped_) scanOne();
    tokens_.push_back(std::make_unique<ScannedToken>(antlr4::Token::EOF,
                                                     antlr4::Token::DEFAULT_CHANNEL, "<EOF>", line_,
                                                     column_, code_point_, code_point_ - 1));
    return std::move(tokens_);
  }

 private:
  char at(std::size_t i) const { return i < text_.size() ? text_[i] : '\0'; }
  bool startsWith(std::size_t i, std::string_view s) const {
    return text_.substr(i, s.size()) == s;
  }
  /// The byte length of the code point starting at `i`.
  std::size_t codePointLength(std::size_t i) const {
    auto c = static_cast<unsigned char>(text_[i]);
    std::size_t n = c < 0x80 ? 1 : c < 0xE0 ? 2 : c < 0xF0 ? 3 : 4;
    return std::min(n, text_.size() - i);
  }

  /// [0-9]+ ('_' [0-9]+)* starting at `i` (a digit); returns its end.
  std::size_t digits(std::size_t i) const {
    while (isDigit(at(i))) ++i;
    while (at(i) == '_' && isDigit(at(i + 1))) {
      i += 1;
      while (isDigit(at(i))) ++i;
    }
    return i;
  }
  std::size_t unitLength(std::size_t i) const {
    if (startsWith(i, "min")) return 3;
    if (startsWith(i, "ns") || startsWith(i, "us") || startsWith(i, "ms")) return 2;
    if (at(i) == 's' || at(i) == 'h') return 1;
    return 0;
  }
  std::size_t exponentLength(std::size_t i) const {
    if (at(i) != 'e' && at(i) != 'E') return 0;
    std::size_t j = i + 1;
    if (at(j) == '+' || at(j) == '-') ++j;
    if (!isDigit(at(j))) return 0;
    while (isDigit(at(j))) ++j;
    return j - i;
  }

  /// DURATION, FLOAT or INT: the longest match, earlier rule on a tie.
  void scanNumber() {
    std::size_t end = digits(pos_);
    std::size_t fraction = at(end) == '.' && isDigit(at(end + 1)) ? digits(end + 1) : 0;
    std::size_t type = CanopyLexer::INT, best = end;
    std::size_t unit_at = fraction ? fraction : end;
    if (std::size_t u = unitLength(unit_at)) {
      type = CanopyLexer::DURATION;
      best = unit_at + u;
    }
    std::size_t float_end = fraction ? fraction + exponentLength(fraction)
                                     : (exponentLength(end) ? end + exponentLength(end) : 0);
    if (float_end > best) {
      type = CanopyLexer::FLOAT;
      best = float_end;
    }
    emit(type, best - pos_);
  }

  void scanString() {
    std::size_t i = pos_ + 1;
    while (i < text_.size()) {
      char c = text_[i];
      if (c == '"') {
        emit(CanopyLexer::STRING, i + 1 - pos_);
        return;
      }
      if (c == '\r' || c == '\n') break;
      if (c == '\\') {
        if (i + 1 >= text_.size()) break;
        i += 1 + codePointLength(i + 1);
        continue;
      }
      i += codePointLength(i);
    }
    emit(CanopyLexer::UNTERMINATED_STRING, i - pos_);
  }

  void scanComment() {
    if (startsWith(pos_, "//")) {
      std::size_t end = text_.find_first_of("\r\n", pos_);
      if (end == std::string_view::npos) end = text_.size();
      bool doc = startsWith(pos_, "///");
      emit(doc ? std::size_t{CanopyLexer::DOC_COMMENT} : std::size_t{CanopyLexer::LINE_COMMENT},
           end - pos_, doc ? std::size_t{CanopyLexer::DOC} : std::size_t{CanopyLexer::COMMENTS});
      return;
    }
    std::size_t close = text_.find("*/", pos_ + 2);
    if (close == std::string_view::npos) {
      emit(CanopyLexer::UNTERMINATED_COMMENT, text_.size() - pos_);
    } else {
      emit(CanopyLexer::BLOCK_COMMENT, close + 2 - pos_, CanopyLexer::COMMENTS);
    }
  }

  void scanOne() {
    char c = text_[pos_];
    if (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f') {
      skip(1);
      return;
    }
    if (isIdentStart(c)) {
      std::size_t end = pos_ + 1;
      while (isIdentPart(at(end))) ++end;
      emit(vocab_.keyword(text_.substr(pos_, end - pos_)), end - pos_);
      return;
    }
    if (isDigit(c)) return scanNumber();
    if (c == '"') return scanString();
    if (c == '/' && (at(pos_ + 1) == '/' || at(pos_ + 1) == '*')) return scanComment();
    for (const auto& [spelling, type] : vocab_.punctuation) {
      if (startsWith(pos_, spelling)) return emit(type, spelling.size());
    }
    emit(CanopyLexer::STRAY, codePointLength(pos_));
  }

  /// Moves past `bytes` bytes, keeping line, column and code-point index.
  void skip(std::size_t bytes) {
    for (std::size_t end = pos_ + bytes; pos_ < end; ++pos_) {
      auto b = static_cast<unsigned char>(text_[pos_]);
      if ((b & 0xC0) == 0x80) continue;
      ++code_point_;
      if (b == '\n') {
        ++line_;
        column_ = 0;
      } else {
        ++column_;
      }
    }
  }

  void emit(std::size_t type, std::size_t bytes,
            std::size_t channel = antlr4::Token::DEFAULT_CHANNEL) {
    std::size_t line = line_, column = column_, start = code_point_;
    std::string_view text = text_.substr(pos_, bytes);
    skip(bytes);
    auto token =
        std::make_unique<ScannedToken>(type, channel, text, line, column, start, code_point_ - 1);
    if (filter_ && !filter_(*token)) stopped_ = true;
    tokens_.push_back(std::move(token));
  }

  std::string_view text_;
  const Vocabulary& vocab_;
  const TokenFilter& filter_;
  bool stopped_ = false;
  std::size_t pos_ = 0;
  std::size_t line_ = 1, column_ = 0, code_point_ = 0;
  std::vector<std::unique_ptr<antlr4::Token>> tokens_;
};

}  // namespace

std::vector<std::unique_ptr<antlr4::Token>> scanTokens(std::string_view text,
                                                       const TokenFilter& filter) {
  return Scanner(text, filter).run();
}

}  // namespace canopy::parse

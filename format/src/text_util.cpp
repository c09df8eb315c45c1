#include "text_util.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>

#include "canopy/format/detail/type_dispatch.h"
#include "canopy/format/duration.h"
#include "canopy/format/tree_spec.h"

namespace canopy::format::detail {

std::string formatDouble(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value < 0 ? "-inf" : "inf";
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  std::string text(buffer, result.ptr);
  if (text.find_first_of(".e") == std::string::npos) text += ".0";
  return text;
}

void appendQuoted(std::string& out, std::string_view text) {
  out += '"';
  for (char c : text) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        out += c;
    }
  }
  out += '"';
}

namespace {

std::string formatPose(const Pose2D& p) {
  return fmt::format("({}, {}, {})", formatDouble(p.x), formatDouble(p.y), formatDouble(p.yaw));
}

template <class T>
std::string formatElement(const T& v) {
  if constexpr (std::is_same_v<T, bool>) {
    return v ? "true" : "false";
  } else if constexpr (std::is_same_v<T, std::int64_t>) {
    return std::to_string(v);
  } else if constexpr (std::is_same_v<T, double>) {
    return formatDouble(v);
  } else if constexpr (std::is_same_v<T, std::string>) {
    std::string out;
    appendQuoted(out, v);
    return out;
  } else if constexpr (std::is_same_v<T, Duration>) {
    return formatDuration(v);
  } else {
    return formatPose(v);
  }
}

}  // namespace

std::string formatValue(const Value& value) {
  return std::visit(
      [&]<class T>(const T& v) -> std::string {
        if constexpr (std::is_same_v<T, std::monostate>) {
          return "";
        } else if constexpr (requires {
                               v.size();
                               typename T::value_type;
                             } &&
                             !std::is_same_v<T, std::string>) {
          if (v.empty()) return fmt::format("[:{}]", typeName({value.type()->base, false}));
          std::string out = "[";
          for (std::size_t i = 0; i < v.size(); ++i) {
            if (i) out += ", ";
            out += formatElement<typename T::value_type>(v[i]);
          }
          return out + "]";
        } else {
          return formatElement<T>(v);
        }
      },
      value.storage());
}

bool Scanner::consume(char c) {
  if (peek() != c) return false;
  ++pos_;
  return true;
}

void Scanner::expect(char c) {
  if (!consume(c)) {
    const char found = peek();
    throw SpecError(found == '\0' ? fmt::format("expected '{}' at the end of the line", c)
                                  : fmt::format("expected '{}', found '{}'", c, found));
  }
}

std::string_view Scanner::word(std::string_view stops) {
  skipSpaces();
  const std::size_t start = pos_;
  while (pos_ < text_.size() && text_[pos_] != ' ' && text_[pos_] != '\t' &&
         stops.find(text_[pos_]) == std::string_view::npos) {
    ++pos_;
  }
  return text_.substr(start, pos_ - start);
}

std::string Scanner::quoted() {
  expect('"');
  std::string out;
  while (true) {
    // Copy the run up to the next quote or backslash at once.
    std::size_t stop = std::min(text_.find('"', pos_), text_.size());
    stop = std::min(stop, text_.substr(0, stop).find('\\', pos_));
    out.append(text_.data() + pos_, stop - pos_);
    pos_ = stop;
    if (pos_ >= text_.size()) throw SpecError("unterminated string");
    const char c = text_[pos_++];
    if (c == '"') return out;
    if (pos_ >= text_.size()) throw SpecError("unterminated string");
    const char e = text_[pos_++];
    switch (e) {
      case 'n':
        out += '\n';
        break;
      case 't':
        out += '\t';
        break;
      case '"':
        out += '"';
        break;
      case '\\':
        out += '\\';
        break;
      default:
        throw SpecError(fmt::format("unknown escape '\\{}' in string", e));
    }
  }
}

template <class Number>
bool Scanner::plainNumber(Number& out) {
  const std::size_t start = pos_;
  const std::string_view token = word();
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, out);
  if (!token.empty() && ec == std::errc() && ptr == end) return true;
  pos_ = start;
  return false;
}

bool Scanner::plainInteger(std::int64_t& out) {
  return plainNumber(out);
}

bool Scanner::plainFloat(double& out) {
  return plainNumber(out);
}

double Scanner::floating() {
  const std::string_view token = word();
  const Value v = number(token, ValueType{BaseType::Float, false});
  // `0ns` is a number too, of another type (the tree fuzzer's UBSan found this one).
  if (!v.get<double>()) throw SpecError(fmt::format("'{}' is not a number", token));
  return *v.get<double>();
}

Value Scanner::number(std::string_view token, std::optional<ValueType> expected) {
  if (token.empty()) throw SpecError("expected a value");
  const bool want_float = expected && expected->base == BaseType::Float;
  if (token == "inf" || token == "-inf" || token == "nan") {
    const double v = token == "nan" ? std::nan("") : (token[0] == '-' ? -INFINITY : INFINITY);
    return Value(v);
  }
  std::int64_t integer = 0;
  const char* begin = token.data();
  const char* end = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(begin, end, integer);
  if (ec == std::errc() && ptr == end) {
    if (want_float) return Value(static_cast<double>(integer));
    return Value(integer);
  }
  // Only a token ending in a letter can be a duration: floats skip the duration parser.
  if (const char last = token.back();
      (last >= 'a' && last <= 'z') || (last >= 'A' && last <= 'Z')) {
    DurationParse duration = parseDuration(token);
    if (duration) return Value(*duration.value);
    if (duration.problem != DurationProblem::Syntax) throw SpecError(std::move(duration.error));
  }
  double floating = 0;
  auto [fptr, fec] = std::from_chars(begin, end, floating);
  if (fec == std::errc() && fptr == end) return Value(floating);
  throw SpecError(fmt::format("'{}' is not a value", token));
}

Value Scanner::scalar(std::optional<ValueType> expected) {
  const char c = peek();
  if (c == '"') return Value(quoted());
  if (c == '(') {
    ++pos_;
    Pose2D p;
    p.x = floating();
    expect(',');
    p.y = floating();
    expect(',');
    p.yaw = floating();
    expect(')');
    return Value(p);
  }
  const std::string_view token = word();
  if (token == "true") return Value(true);
  if (token == "false") return Value(false);
  return number(token, expected);
}

namespace {

template <class T>
bool appendElement(std::vector<T>& out, const Value& v) {
  if (const T* e = v.get<T>()) {
    out.push_back(*e);
    return true;
  }
  if constexpr (std::is_same_v<T, double>) {
    if (const std::int64_t* i = v.get<std::int64_t>()) {
      out.push_back(static_cast<double>(*i));
      return true;
    }
  }
  return false;
}

}  // namespace

Value Scanner::literal(std::optional<ValueType> expected) {
  if (peek() != '[') {
    Value v = scalar(expected);
    return v;
  }
  ++pos_;
  if (consume(':')) {
    const std::string_view name = word();
    expect(']');
    const auto element = typeFromName(name);
    if (!element || element->is_array) throw SpecError(fmt::format("'{}' is not a type", name));
    return Value::zero({element->base, true});
  }
  std::vector<Value> elements;
  if (!consume(']')) {
    do {
      std::optional<ValueType> element_type;
      if (expected) element_type = ValueType{expected->base, false};
      elements.push_back(scalar(element_type));
    } while (consume(','));
    expect(']');
  }
  if (elements.empty()) {
    if (!expected) throw SpecError("an empty array needs its type: write [:int]");
    return Value::zero(*expected);
  }
  // The element type: the expected one, else the first element's (ints widen to floats).
  BaseType base = expected ? expected->base : elements[0].type()->base;
  if (!expected && base == BaseType::Int) {
    for (const Value& e : elements) {
      if (e.type()->base == BaseType::Float) base = BaseType::Float;
    }
  }
  return visitType({base, true}, [&]<class A>(std::type_identity<A>) -> Value {
    if constexpr (std::is_same_v<A, std::any> || std::is_same_v<A, std::string> ||
                  !requires { typename A::value_type; }) {
      throw SpecError("arrays of opaque values do not exist");
    } else {
      A out;
      for (const Value& e : elements) {
        if (!appendElement(out, e)) throw SpecError("array elements must all have one type");
      }
      return Value(std::move(out));
    }
  });
}

// ------------------------------------------------------------------ JSON

namespace {

constexpr int kMaxJsonDepth = 256;

bool isJsonSpace(char c) {
  return c == ' ' || c == '\n' || c == '\t' || c == '\r';
}

int hexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

/// Four hex digits at text[at..]; -1 when they are not.
int hex4(std::string_view text, std::size_t at) {
  if (at + 4 > text.size()) return -1;
  int v = 0;
  for (std::size_t i = at; i < at + 4; ++i) {
    const int d = hexDigit(text[i]);
    if (d < 0) return -1;
    v = v * 16 + d;
  }
  return v;
}

/// Length of the well-formed UTF-8 sequence starting at text[at] (a byte >= 0x80), or 0.
std::size_t utf8Sequence(std::string_view text, std::size_t at) {
  const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(text[i]); };
  const unsigned char c = byte(at);
  std::size_t n = 0;
  unsigned char lo = 0x80, hi = 0xBF;  // the allowed range of the second byte
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;  // no surrogates
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (at + n > text.size()) return 0;
  if (byte(at + 1) < lo || byte(at + 1) > hi) return 0;
  for (std::size_t i = 2; i < n; ++i) {
    if (byte(at + i) < 0x80 || byte(at + i) > 0xBF) return 0;
  }
  return n;
}

void appendUtf8(std::string& out, std::uint32_t cp) {
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xC0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    out += static_cast<char>(0xE0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (cp >> 18));
    out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  }
}

}  // namespace

bool JsonDocument::parse(std::string_view text) {
  text_ = text;
  pos_ = 0;
  values_.clear();
  // Roughly one value per 24 bytes of two-space-indented JSON: one allocation, mostly.
  values_.reserve(text.size() / 24 + 8);
  if (!value({}, 0)) {
    values_.clear();
    return false;
  }
  skipSpaces();
  if (pos_ != text_.size()) {
    values_.clear();
    return false;
  }
  return true;
}

void JsonDocument::skipSpaces() {
  while (pos_ < text_.size() && isJsonSpace(text_[pos_])) ++pos_;
}

bool JsonDocument::stringToken(std::string_view& out, bool& escaped) {
  // At the opening quote.
  const std::size_t start = ++pos_;
  escaped = false;
  while (pos_ < text_.size()) {
    const char c = text_[pos_];
    if (c == '"') {
      out = text_.substr(start, pos_ - start);
      ++pos_;
      return true;
    }
    if (static_cast<unsigned char>(c) < 0x20) return false;
    if (c == '\\') {
      escaped = true;
      if (++pos_ >= text_.size()) return false;
      switch (text_[pos_]) {
        case '"':
        case '\\':
        case '/':
        case 'b':
        case 'f':
        case 'n':
        case 'r':
        case 't':
          ++pos_;
          break;
        case 'u': {
          const int unit = hex4(text_, pos_ + 1);
          if (unit < 0) return false;
          pos_ += 5;
          if (unit >= 0xDC00 && unit <= 0xDFFF) return false;  // a lone low surrogate
          if (unit >= 0xD800 && unit <= 0xDBFF) {
            if (pos_ + 1 >= text_.size() || text_[pos_] != '\\' || text_[pos_ + 1] != 'u')
              return false;
            const int low = hex4(text_, pos_ + 2);
            if (low < 0xDC00 || low > 0xDFFF) return false;
            pos_ += 6;
          }
          break;
        }
        default:
          return false;
      }
      continue;
    }
    if (static_cast<unsigned char>(c) >= 0x80) {
      const std::size_t n = utf8Sequence(text_, pos_);
      if (n == 0) return false;
      pos_ += n;
      continue;
    }
    ++pos_;
  }
  return false;
}

bool JsonDocument::number() {
  const std::size_t start = pos_;
  auto digits = [&] {
    const std::size_t from = pos_;
    while (pos_ < text_.size() && text_[pos_] >= '0' && text_[pos_] <= '9') ++pos_;
    return pos_ > from;
  };
  if (pos_ < text_.size() && text_[pos_] == '-') ++pos_;
  if (pos_ < text_.size() && text_[pos_] == '0') {
    ++pos_;
  } else if (!digits()) {
    return false;
  }
  bool integral = true;
  if (pos_ < text_.size() && text_[pos_] == '.') {
    ++pos_;
    if (!digits()) return false;
    integral = false;
  }
  if (pos_ < text_.size() && (text_[pos_] == 'e' || text_[pos_] == 'E')) {
    ++pos_;
    if (pos_ < text_.size() && (text_[pos_] == '+' || text_[pos_] == '-')) ++pos_;
    if (!digits()) return false;
    integral = false;
  }
  Value& v = values_.back();
  v.kind = Kind::Number;
  v.flag = integral;
  v.text = text_.substr(start, pos_ - start);
  return true;
}

bool JsonDocument::value(std::string_view key, int depth) {
  if (depth > kMaxJsonDepth) return false;
  skipSpaces();
  if (pos_ >= text_.size()) return false;
  const auto index = static_cast<std::uint32_t>(values_.size());
  values_.push_back(Value{});
  values_.back().key = key;
  const char c = text_[pos_];
  auto literal = [&](std::string_view word, Kind kind, bool flag) {
    if (text_.substr(pos_, word.size()) != word) return false;
    pos_ += word.size();
    values_[index].kind = kind;
    values_[index].flag = flag;
    return true;
  };
  bool ok = true;
  switch (c) {
    case '"': {
      std::string_view s;
      bool escaped = false;
      ok = stringToken(s, escaped);
      values_[index].kind = Kind::String;
      values_[index].text = s;
      values_[index].escaped = escaped;
      break;
    }
    case '[':
    case '{': {
      const bool object = c == '{';
      values_[index].kind = object ? Kind::Object : Kind::Array;
      ++pos_;
      skipSpaces();
      const char close = object ? '}' : ']';
      if (pos_ < text_.size() && text_[pos_] == close) {
        ++pos_;
        break;
      }
      while (ok) {
        std::string_view member_key;
        if (object) {
          skipSpaces();
          bool escaped = false;
          if (pos_ >= text_.size() || text_[pos_] != '"' || !stringToken(member_key, escaped))
            return false;
          // An escaped key keeps its raw text: member() compares decoded keys then.
          skipSpaces();
          if (pos_ >= text_.size() || text_[pos_] != ':') return false;
          ++pos_;
        }
        if (!value(object ? member_key : std::string_view(), depth + 1)) return false;
        skipSpaces();
        if (pos_ >= text_.size()) return false;
        if (text_[pos_] == ',') {
          ++pos_;
          continue;
        }
        if (text_[pos_] != close) return false;
        ++pos_;
        break;
      }
      break;
    }
    case 't':
      ok = literal("true", Kind::Bool, true);
      break;
    case 'f':
      ok = literal("false", Kind::Bool, false);
      break;
    case 'n':
      ok = literal("null", Kind::Null, false);
      break;
    default:
      ok = number();
      break;
  }
  values_[index].end = static_cast<std::uint32_t>(values_.size());
  return ok;
}

std::uint32_t JsonDocument::member(std::uint32_t object, std::string_view key) const {
  if (values_[object].kind != Kind::Object) return 0;
  for (std::uint32_t c = object + 1; c < values_[object].end; c = values_[c].end) {
    const std::string_view k = values_[c].key;
    if (k == key) return c;
    if (k.find('\\') != std::string_view::npos) {
      Value raw;
      raw.text = k;
      raw.escaped = true;
      if (string(raw) == key) return c;
    }
  }
  return 0;
}

std::string JsonDocument::string(const Value& v) {
  if (!v.escaped) return std::string(v.text);
  // The text was checked when parsed: every escape is complete and well-formed.
  std::string out;
  out.reserve(v.text.size());
  const std::string_view t = v.text;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] != '\\') {
      out += t[i];
      continue;
    }
    const char e = t[++i];
    switch (e) {
      case 'b':
        out += '\b';
        break;
      case 'f':
        out += '\f';
        break;
      case 'n':
        out += '\n';
        break;
      case 'r':
        out += '\r';
        break;
      case 't':
        out += '\t';
        break;
      case 'u': {
        std::uint32_t cp = static_cast<std::uint32_t>(hex4(t, i + 1));
        i += 4;
        if (cp >= 0xD800 && cp <= 0xDBFF) {
          const auto low = static_cast<std::uint32_t>(hex4(t, i + 3));
          cp = 0x10000 + ((cp - 0xD800) << 10) + (low - 0xDC00);
          i += 6;
        }
        appendUtf8(out, cp);
        break;
      }
      default:  // " \ /
        out += e;
        break;
    }
  }
  return out;
}

std::optional<std::int64_t> JsonDocument::integer(const Value& v) {
  if (v.kind != Kind::Number || !v.flag) return std::nullopt;
  std::int64_t out = 0;
  const char* end = v.text.data() + v.text.size();
  const auto [ptr, ec] = std::from_chars(v.text.data(), end, out);
  if (ec != std::errc() || ptr != end) return std::nullopt;
  return out;
}

}  // namespace canopy::format::detail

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

}  // namespace canopy::format::detail

namespace canopy::format {

std::string formatValue(const Value& value) {
  return detail::formatValue(value);
}

}  // namespace canopy::format

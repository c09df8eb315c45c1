#include "canopy/format/tree_format.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <iterator>
#include <unordered_map>
#include <utility>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "canopy/format/detail/expression_detail.h"
#include "canopy/format/detail/spec_check.h"
#include "canopy/format/duration.h"
#include "text_util.h"

namespace canopy::format {

TreeFormatError::TreeFormatError(int line, const std::string& problem)
    : SpecError(fmt::format("line {}: {}", line, problem)), line_(line) {}

namespace {

constexpr std::string_view kHeader = "canopy-tree 2";
/// Version 1 is version 2 without `source` declarations and `at=`.
constexpr std::string_view kHeaderVersion1 = "canopy-tree 1";

std::int64_t paramValue(const NodeSpec& n, const KindParam& p) {
  switch (p.field) {
    case ParamField::Count:
      return n.count;
    case ParamField::Count2:
      return n.count2;
    case ParamField::Flag:
      return n.flag ? 1 : 0;
    case ParamField::Duration:
      return n.duration.count();
  }
  return 0;
}

void writeSlotList(std::string& out, const TreeSpec& spec, const std::vector<std::int32_t>& slots) {
  out += '[';
  for (std::size_t i = 0; i < slots.size(); ++i) {
    if (i) out += ", ";
    out += spec.blackboard.slots[static_cast<std::size_t>(slots[i])].name;
  }
  out += ']';
}

void writeNode(std::string& out, const TreeSpec& spec, std::uint32_t index, int depth) {
  const NodeSpec& n = spec.nodes[index];
  out.append(static_cast<std::size_t>(depth) * 2, ' ');
  const KindInfo& k = kindInfo(n.kind);
  out += k.name;
  out += ' ';
  out += n.name;
  for (const KindParam& p : k.params) {
    const std::int64_t v = paramValue(n, p);
    if (p.field == ParamField::Duration) {
      out += fmt::format(" {}={}", p.key, formatDuration(Duration{v}));
    } else if (p.field == ParamField::Flag) {
      out += fmt::format(" {}={}", p.key, v ? "true" : "false");
    } else {
      out += fmt::format(" {}={}", p.key, v);
    }
  }
  if (n.kind == NodeKind::UserNode || n.kind == NodeKind::ForEach) out += " type=" + n.userType();
  if (k.uses_channel) out += " channel=" + spec.channels[static_cast<std::size_t>(n.channel)].name;
  for (const PortBinding& b : n.ports()) {
    out += " ." + b.port + "=";
    if (b.slot >= 0) {
      out += "$" + spec.blackboard.slots[static_cast<std::size_t>(b.slot)].name;
    } else {
      out += detail::formatValue(b.constant);
    }
  }
  if (k.uses_expression) {
    const Expression& e = spec.expressions[static_cast<std::size_t>(n.expression)];
    out += " {" + disassembleExpression(e, spec.blackboard) + "}";
    if (!e.source.empty()) {
      out += " source=";
      detail::appendQuoted(out, e.source);
    }
  }
  if (!n.doc().empty()) {
    out += " doc=";
    detail::appendQuoted(out, n.doc());
  }
  if (!spec.origins.empty() && spec.origins[index].line != 0) {
    const NodeOrigin& o = spec.origins[index];
    fmt::format_to(std::back_inserter(out), " at={}:{}:{}", o.file + 1, o.line, o.column);
  }
  out += '\n';
}

}  // namespace

std::string writeTree(const TreeSpec& spec) {
  std::string out;
  out.reserve(spec.nodes.size() * 48 + 256);
  out += kHeader;
  out += "\nhost " + spec.host + "\nperiod " + formatDuration(spec.tick_period) + "\n";
  for (std::size_t i = 0; i < spec.sources.size(); ++i) {
    out += fmt::format("source {} ", i + 1);
    detail::appendQuoted(out, spec.sources[i]);
    out += '\n';
  }
  for (const SlotSpec& s : spec.blackboard.slots) {
    out += s.is_parameter ? "param " : "slot ";
    out += s.name + " " + typeName(s.type);
    if (s.type.base == BaseType::Opaque) out += " " + s.opaque_type;
    if (!s.initial.empty()) out += " = " + detail::formatValue(s.initial);
    out += '\n';
  }
  for (const ChannelSpec& ch : spec.channels) {
    out += "channel " + ch.name + (ch.role == ChannelRole::Client ? " client" : " server");
    out += " command=";
    writeSlotList(out, spec, ch.command_slots);
    out += " state=";
    writeSlotList(out, spec, ch.state_slots);
    out += '\n';
  }
  out += "tree\n";
  std::vector<std::uint32_t> open;
  for (std::uint32_t i = 0; i < spec.nodes.size(); ++i) {
    while (!open.empty() && spec.nodes[open.back()].end <= i) open.pop_back();
    writeNode(out, spec, i, static_cast<int>(open.size()));
    open.push_back(i);
  }
  return out;
}

namespace {

/// How often `a` and `b` occur in `text`. With SSE2, sixteen bytes a step in byte-wide counters
/// (a plain loop widens every byte to a 64-bit lane and showed in the load profile).
std::pair<std::size_t, std::size_t> countTwo(std::string_view text, char a, char b) {
  std::size_t na = 0, nb = 0, i = 0;
#if defined(__SSE2__)
  const __m128i va = _mm_set1_epi8(a), vb = _mm_set1_epi8(b), zero = _mm_setzero_si128();
  while (i + 16 <= text.size()) {
    // At most 255 steps before the byte counters could wrap.
    __m128i ca = zero, cb = zero;
    for (int step = 0; step < 255 && i + 16 <= text.size(); ++step, i += 16) {
      const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(text.data() + i));
      ca = _mm_sub_epi8(ca, _mm_cmpeq_epi8(v, va));
      cb = _mm_sub_epi8(cb, _mm_cmpeq_epi8(v, vb));
    }
    const __m128i sa = _mm_sad_epu8(ca, zero), sb = _mm_sad_epu8(cb, zero);
    na += static_cast<std::size_t>(_mm_cvtsi128_si64(sa) + _mm_extract_epi16(sa, 4));
    nb += static_cast<std::size_t>(_mm_cvtsi128_si64(sb) + _mm_extract_epi16(sb, 4));
  }
#endif
  for (; i < text.size(); ++i) {
    na += text[i] == a;
    nb += text[i] == b;
  }
  return {na, nb};
}

class TreeReader {
 public:
  explicit TreeReader(std::string_view text) : text_(text) {}

  TreeSpec read() {
    reserveFromCounts();
    bool header = false;
    bool in_tree = false;
    while (nextLine()) {
      if (!header) {
        if (line_ == kHeaderVersion1) {
          version1_ = true;
        } else if (line_ != kHeader) {
          fail(fmt::format("the first line must be \"{}\" (or \"{}\")", kHeader, kHeaderVersion1));
        }
        header = true;
        continue;
      }
      if (in_tree) {
        nodeLine();
      } else if (line_ == "tree") {
        in_tree = true;
      } else {
        declaration();
      }
    }
    if (!header) fail(fmt::format("empty file: the first line must be \"{}\"", kHeader));
    if (!in_tree) fail("no \"tree\" section");
    closeDeeperThan(0);
    if (spec_.nodes.empty()) fail("the tree section has no nodes");
    // Nodes without at= (made by hand) have no position; a file without sources, no origins.
    if (!spec_.sources.empty()) spec_.origins.resize(spec_.nodes.size());
    try {
      detail::SealAccess::validateAndSeal(spec_);
    } catch (const SpecError& e) {
      // Point at the node's line when the message names one.
      fail(e.what(), node_lines_.empty() ? line_number_ : lineOfProblem(e.what()));
    }
    return std::move(spec_);
  }

 private:
  /// One pass over the text: lines bound the nodes, braces the expressions.
  void reserveFromCounts() {
    const auto [newlines, braces] = countTwo(text_, '\n', '{');
    const std::size_t lines = newlines + 1;
    spec_.nodes.reserve(lines);
    spec_.expressions.reserve(braces);
    node_lines_.reserve(lines);
  }

  bool nextLine() {
    while (pos_ < text_.size()) {
      const std::size_t end = text_.find('\n', pos_);
      const std::size_t stop = end == std::string_view::npos ? text_.size() : end;
      line_ = text_.substr(pos_, stop - pos_);
      if (!line_.empty() && line_.back() == '\r') line_.remove_suffix(1);
      pos_ = stop + 1;
      ++line_number_;
      const std::size_t first = line_.find_first_not_of(' ');
      if (first == std::string_view::npos || line_[first] == '#') continue;
      return true;
    }
    return false;
  }

  [[noreturn]] void fail(const std::string& problem, int line = 0) const {
    throw TreeFormatError(line ? line : std::max(line_number_, 1), problem);
  }

  int lineOfProblem(std::string_view message) const {
    // validateTree names nodes as "node N '...'"; map N back to its line.
    const std::size_t at = message.find("node ");
    if (at == std::string_view::npos) return line_number_;
    std::size_t index = 0;
    std::size_t p = at + 5;
    bool digits = false;
    while (p < message.size() && message[p] >= '0' && message[p] <= '9') {
      index = index * 10 + static_cast<std::size_t>(message[p++] - '0');
      digits = true;
    }
    if (!digits || index >= node_lines_.size()) return line_number_;
    return node_lines_[index];
  }

  template <class F>
  auto guarded(F&& f) {
    try {
      return f();
    } catch (const TreeFormatError&) {
      throw;
    } catch (const SpecError& e) {
      fail(e.what());
    }
  }

  std::int32_t slotNamed(std::string_view name) {
    const auto it = slot_index_.find(name);
    if (it == slot_index_.end()) fail(fmt::format("no slot named '{}'", name));
    return it->second;
  }

  void declaration() {
    detail::Scanner sc(line_);
    const std::string_view keyword = sc.word();
    guarded([&] {
      if (keyword == "host") {
        spec_.host = std::string(sc.word());
      } else if (keyword == "period") {
        const Value v = sc.literal();
        if (!v.get<Duration>()) fail("period expects a duration such as 100ms");
        spec_.tick_period = *v.get<Duration>();
      } else if (keyword == "slot" || keyword == "param") {
        slotDeclaration(sc, keyword == "param");
      } else if (keyword == "channel") {
        channelDeclaration(sc);
      } else if (keyword == "source" && !version1_) {
        std::int64_t number = 0;
        if (!sc.plainInteger(number) ||
            number != static_cast<std::int64_t>(spec_.sources.size()) + 1) {
          fail(fmt::format("expected source {} \"FILE\": sources are numbered from 1 in order",
                           spec_.sources.size() + 1));
        }
        spec_.sources.push_back(sc.quoted());
        // A file with sources has an origin per node: one allocation, not one per doubling.
        spec_.origins.reserve(spec_.nodes.capacity());
      } else {
        fail(fmt::format("unknown declaration '{}'", keyword));
      }
      if (!sc.atEnd()) fail(fmt::format("unexpected '{}'", sc.rest()));
    });
  }

  void slotDeclaration(detail::Scanner& sc, bool parameter) {
    SlotSpec s;
    const std::string_view name = sc.word();  // a view into the text: stable map key
    s.name = std::string(name);
    if (s.name.empty()) fail("a slot needs a name");
    if (!detail::plainWord(name)) fail(fmt::format("slot '{}': control characters", name));
    const std::string_view type_name = sc.word("=");
    const auto type = typeFromName(type_name);
    if (!type) fail(fmt::format("'{}' is not a type", type_name));
    s.type = *type;
    s.is_parameter = parameter;
    if (type->base == BaseType::Opaque) {
      s.opaque_type = std::string(sc.word());
      if (s.opaque_type.empty()) fail("an opaque slot names its user type: slot p opaque Path");
    } else if (sc.consume('=')) {
      s.initial = sc.literal(s.type);
      if (*s.initial.type() != s.type) {
        fail(fmt::format("slot '{}' is {} but its initial value is {}", s.name, typeName(s.type),
                         typeName(*s.initial.type())));
      }
    }
    if (slot_index_.contains(s.name)) fail(fmt::format("slot '{}' is declared twice", s.name));
    slot_index_.emplace(name, static_cast<std::int32_t>(spec_.blackboard.slots.size()));
    spec_.blackboard.slots.push_back(std::move(s));
  }

  std::vector<std::int32_t> slotList(detail::Scanner& sc, std::string_view key) {
    const std::string_view k = sc.word();
    if (k != key) fail(fmt::format("expected {}=[...]", key));
    sc.expect('=');
    sc.expect('[');
    std::vector<std::int32_t> out;
    if (sc.consume(']')) return out;
    do {
      out.push_back(slotNamed(sc.word()));
    } while (sc.consume(','));
    sc.expect(']');
    return out;
  }

  void channelDeclaration(detail::Scanner& sc) {
    ChannelSpec ch;
    const std::string_view name = sc.word();
    ch.name = std::string(name);
    if (channel_index_.contains(name)) fail(fmt::format("channel '{}' is declared twice", name));
    channel_index_.emplace(name, static_cast<std::int32_t>(spec_.channels.size()));
    const std::string_view role = sc.word();
    if (role == "client") {
      ch.role = ChannelRole::Client;
    } else if (role == "server") {
      ch.role = ChannelRole::Server;
    } else {
      fail("a channel's role is client or server");
    }
    ch.command_slots = slotList(sc, "command");
    ch.state_slots = slotList(sc, "state");
    spec_.channels.push_back(std::move(ch));
  }

  void closeDeeperThan(std::size_t depth) {
    while (open_.size() > depth) {
      spec_.nodes[open_.back()].end = static_cast<std::uint32_t>(spec_.nodes.size());
      open_.pop_back();
    }
  }

  void nodeLine() {
    const std::size_t indent = line_.find_first_not_of(' ');
    if (indent % 2 != 0) fail("indentation must be a multiple of two spaces");
    const std::size_t depth = indent / 2;
    if (depth > open_.size()) fail("this line is indented deeper than a child of the line above");
    if (depth == 0 && !spec_.nodes.empty()) fail("a second root: the tree has one root node");
    closeDeeperThan(depth);
    detail::Scanner sc(line_.substr(indent));
    const std::string_view kind_name = sc.word();
    const auto kind = kindFromName(kind_name);
    if (!kind) fail(fmt::format("unknown node kind '{}'", kind_name));
    const std::string_view name = sc.word();
    if (name.empty()) fail("a node needs a name after its kind");
    // Built in place: moving a NodeSpec showed in profiles.
    open_.push_back(static_cast<std::uint32_t>(spec_.nodes.size()));
    node_lines_.push_back(line_number_);
    NodeSpec& n = spec_.nodes.emplace_back();
    n.kind = *kind;
    n.name = name;
    guarded([&] { nodeAttributes(sc, n); });
  }

  void nodeAttributes(detail::Scanner& sc, NodeSpec& n) {
    const KindInfo& k = kindInfo(n.kind);
    std::uint32_t seen = 0;  // a bit per parameter: no allocation per node
    for (const KindParam& p : k.params) setParam(n, p, p.default_value);
    while (!sc.atEnd()) {
      if (sc.peek() == '{') {
        if (!k.uses_expression) fail(fmt::format("{} takes no expression", k.name));
        expression(sc, n);
        continue;
      }
      if (sc.consume('.')) {
        PortBinding b;
        b.port = std::string(sc.word());
        sc.expect('=');
        if (sc.consume('$')) {
          b.slot = slotNamed(sc.word());
        } else {
          b.constant = sc.literal();
        }
        n.mutableDetails().ports.push_back(std::move(b));
        continue;
      }
      const std::string_view key = sc.word();
      if (key.empty()) fail(fmt::format("unexpected '{}'", sc.peek()));
      sc.expect('=');
      if (detail::sameWord(key, "doc")) {
        n.mutableDetails().doc = sc.quoted();
      } else if (detail::sameWord(key, "type")) {
        n.mutableDetails().user_type = std::string(sc.word());
      } else if (detail::sameWord(key, "channel")) {
        const std::string_view name = sc.word();
        const auto it = channel_index_.find(name);
        if (it == channel_index_.end()) fail(fmt::format("no channel named '{}'", name));
        n.channel = it->second;
      } else if (detail::sameWord(key, "at") && !version1_) {
        origin(sc);
      } else if (detail::sameWord(key, "source")) {
        if (n.expression < 0) fail("source= must follow the expression");
        spec_.expressions[static_cast<std::size_t>(n.expression)].source = sc.quoted();
      } else {
        std::size_t index = k.params.size();
        for (std::size_t p = 0; p < k.params.size(); ++p) {
          if (k.params[p].key == key) index = p;
        }
        if (index == k.params.size()) fail(fmt::format("{} has no parameter '{}'", k.name, key));
        if (seen & (1u << index)) fail(fmt::format("parameter '{}' is given twice", key));
        seen |= 1u << index;
        paramFromText(sc, n, k.params[index]);
      }
    }
  }

  /// `at=FILE:LINE:COLUMN`, FILE a `source` number.
  void origin(detail::Scanner& sc) {
    const std::string_view text = sc.word();
    NodeOrigin o;
    const char* p = text.data();
    const char* const end = p + text.size();
    std::uint32_t* const fields[] = {&o.file, &o.line, &o.column};
    for (std::size_t f = 0; f < 3; ++f) {
      if (f > 0 && (p == end || *p++ != ':')) p = nullptr;
      const auto [next, ec] = p ? std::from_chars(p, end, *fields[f]) : std::from_chars_result{};
      if (!p || ec != std::errc() || *fields[f] == 0) {
        fail(fmt::format("at= expects FILE:LINE:COLUMN, each from 1, not '{}'", text));
      }
      p = next;
    }
    if (p != end) fail(fmt::format("at= expects FILE:LINE:COLUMN, each from 1, not '{}'", text));
    if (o.file > spec_.sources.size()) {
      fail(fmt::format("at= names source {}, and {} are declared", o.file, spec_.sources.size()));
    }
    --o.file;
    spec_.origins.resize(spec_.nodes.size());
    spec_.origins.back() = o;
  }

  static void setParam(NodeSpec& n, const KindParam& p, std::int64_t v) {
    switch (p.field) {
      case ParamField::Count:
        n.count = v;
        break;
      case ParamField::Count2:
        n.count2 = v;
        break;
      case ParamField::Flag:
        n.flag = v != 0;
        break;
      case ParamField::Duration:
        n.duration = Duration{v};
        break;
    }
  }

  void paramFromText(detail::Scanner& sc, NodeSpec& n, const KindParam& p) {
    Value v;
    try {
      v = sc.literal();
    } catch (const SpecError&) {
      v = Value();
    }
    switch (p.field) {
      case ParamField::Duration:
        if (!v.get<Duration>()) fail(fmt::format("'{}' expects a duration such as 100ms", p.key));
        setParam(n, p, v.get<Duration>()->count());
        break;
      case ParamField::Flag:
        if (!v.get<bool>()) fail(fmt::format("'{}' expects true or false", p.key));
        setParam(n, p, *v.get<bool>() ? 1 : 0);
        break;
      default:
        if (!v.get<std::int64_t>()) fail(fmt::format("'{}' expects an integer", p.key));
        setParam(n, p, *v.get<std::int64_t>());
        break;
    }
  }

  void expression(detail::Scanner& sc, NodeSpec& n) {
    if (n.expression >= 0) fail("a node has one expression");
    const std::string_view rest = sc.rest();
    const std::size_t open = rest.find('{');
    // Most expressions hold no string constant: the first '}' closes them.
    std::size_t close = rest.find('}', open + 1);
    const bool has_quote =
        close != std::string_view::npos &&
        rest.substr(open + 1, close - open - 1).find('"') != std::string_view::npos;
    if (has_quote) close = std::string_view::npos;
    bool quoted = false;
    for (std::size_t i = open + 1; has_quote && i < rest.size(); ++i) {
      if (quoted && rest[i] == '\\') {
        ++i;
      } else if (rest[i] == '"') {
        quoted = !quoted;
      } else if (!quoted && rest[i] == '}') {
        close = i;
        break;
      }
    }
    if (close == std::string_view::npos) fail("the expression's '{' is never closed");
    n.expression = static_cast<std::int32_t>(spec_.expressions.size());
    spec_.expressions.push_back(detail::assembleExpression(rest.substr(open + 1, close - open - 1),
                                                           spec_.blackboard, {&findSlot, this}));
    sc = detail::Scanner(rest.substr(close + 1));
  }

  std::string_view text_;
  std::size_t pos_ = 0;
  std::string_view line_;
  int line_number_ = 0;
  TreeSpec spec_;
  std::unordered_map<std::string_view, std::int32_t> slot_index_;
  /// For the assembler: slots by name through slot_index_, not a linear search. Neighbouring
  /// expressions mostly name the same slots: the last one found is tried first.
  static std::int32_t findSlot(void* self, std::string_view name) {
    auto& r = *static_cast<TreeReader*>(self);
    if (r.last_slot_ >= 0 && detail::sameWord(name, r.last_slot_name_)) return r.last_slot_;
    const auto it = r.slot_index_.find(name);
    if (it == r.slot_index_.end()) return -1;
    r.last_slot_name_ = it->first;
    r.last_slot_ = it->second;
    return r.last_slot_;
  }
  std::string_view last_slot_name_;
  std::int32_t last_slot_ = -1;
  std::unordered_map<std::string_view, std::int32_t> channel_index_;
  std::vector<std::uint32_t> open_;
  std::vector<int> node_lines_;
  bool version1_ = false;  ///< `canopy-tree 1`: no sources, no origins.
};

}  // namespace

TreeSpec readTree(std::string_view text) {
  return TreeReader(text).read();
}

}  // namespace canopy::format

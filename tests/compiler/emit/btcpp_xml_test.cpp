// `--emit=btcpp-xml`: every example and split golden program exports, for
// each host, a well-formed document whose trees use only BT.CPP built-ins or
// nodes its TreeNodesModel declares, with declared ports only. The checker
// is strict on purpose; the tests at the bottom feed it broken documents.

#include "canopy/compiler/emit/btcpp_xml.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "canopy/compiler/compilation.h"

namespace {

// ------------------------------------------------------ a strict XML reader

struct XmlElement {
  std::string name;
  std::vector<std::pair<std::string, std::string>> attributes;  ///< unescaped
  std::vector<XmlElement> children;

  const std::string* attribute(const std::string& key) const {
    for (const auto& [k, v] : attributes) {
      if (k == key) return &v;
    }
    return nullptr;
  }
};

/// Parses one document or says why it is not well-formed: one root element,
/// balanced tags, quoted attributes without duplicates, `<` never and `&`
/// only as a known entity inside attribute values and text, comments
/// without `--`.
class XmlReader {
 public:
  explicit XmlReader(const std::string& text) : s_(text) {}

  std::optional<XmlElement> parse() {
    if (s_.compare(0, 5, "<?xml") == 0) {
      size_t end = s_.find("?>");
      if (end == std::string::npos) return fail("unterminated XML declaration");
      i_ = end + 2;
    }
    if (!misc()) return std::nullopt;
    if (i_ >= s_.size() || s_[i_] != '<') return fail("no root element");
    std::optional<XmlElement> root = element(0);
    if (!root) return std::nullopt;
    if (!misc()) return std::nullopt;
    if (i_ != s_.size()) return fail("content after the root element");
    return root;
  }

  const std::string& error() const { return error_; }

 private:
  std::nullopt_t fail(const std::string& why) {
    if (error_.empty()) error_ = why + " at offset " + std::to_string(i_);
    return std::nullopt;
  }

  void spaces() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }

  /// Whitespace and comments.
  bool misc() {
    for (;;) {
      spaces();
      if (s_.compare(i_, 4, "<!--") != 0) return true;
      if (!comment()) return false;
    }
  }

  bool comment() {
    size_t end = s_.find("-->", i_ + 4);
    if (end == std::string::npos) return fail("unterminated comment"), false;
    std::string body = s_.substr(i_ + 4, end - i_ - 4);
    if (body.find("--") != std::string::npos || (!body.empty() && body.back() == '-')) {
      return fail("`--` inside a comment"), false;
    }
    i_ = end + 3;
    return true;
  }

  static bool nameStart(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
  static bool nameChar(char c) {
    return nameStart(c) || std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '.' ||
           c == ':';
  }

  std::optional<std::string> name() {
    if (i_ >= s_.size() || !nameStart(s_[i_])) return fail("expected a name");
    size_t begin = i_;
    while (i_ < s_.size() && nameChar(s_[i_])) ++i_;
    return s_.substr(begin, i_ - begin);
  }

  /// Appends the character `&...;` at `i_` stands for.
  bool entity(std::string& out) {
    size_t end = s_.find(';', i_);
    if (end == std::string::npos || end - i_ > 10) return fail("bare `&`"), false;
    std::string e = s_.substr(i_ + 1, end - i_ - 1);
    static const std::map<std::string, char> named = {
        {"amp", '&'}, {"lt", '<'}, {"gt", '>'}, {"quot", '"'}, {"apos", '\''}};
    if (auto it = named.find(e); it != named.end()) {
      out += it->second;
    } else if (e.size() > 1 && e[0] == '#') {
      bool hex = e[1] == 'x';
      std::string digits = e.substr(hex ? 2 : 1);
      if (digits.empty() || digits.find_first_not_of(hex ? "0123456789abcdefABCDEF"
                                                         : "0123456789") != std::string::npos) {
        return fail("bad character reference"), false;
      }
      out += static_cast<char>(std::stoi(digits, nullptr, hex ? 16 : 10));
    } else {
      return fail("unknown entity `&" + e + ";`"), false;
    }
    i_ = end + 1;
    return true;
  }

  std::optional<std::string> attributeValue() {
    if (i_ >= s_.size() || (s_[i_] != '"' && s_[i_] != '\'')) return fail("unquoted attribute");
    char quote = s_[i_++];
    std::string out;
    while (i_ < s_.size() && s_[i_] != quote) {
      if (s_[i_] == '<') return fail("`<` in an attribute value");
      if (s_[i_] == '&') {
        if (!entity(out)) return std::nullopt;
        continue;
      }
      out += s_[i_++];
    }
    if (i_ >= s_.size()) return fail("unterminated attribute value");
    ++i_;
    return out;
  }

  std::optional<XmlElement> element(int depth) {
    if (depth > 200) return fail("nesting too deep");
    ++i_;  // '<'
    XmlElement e;
    std::optional<std::string> n = name();
    if (!n) return std::nullopt;
    e.name = *n;
    for (;;) {
      size_t before = i_;
      spaces();
      if (i_ >= s_.size()) return fail("unterminated start tag");
      if (s_.compare(i_, 2, "/>") == 0) {
        i_ += 2;
        return e;
      }
      if (s_[i_] == '>') {
        ++i_;
        break;
      }
      if (i_ == before) return fail("attributes must be separated by whitespace");
      std::optional<std::string> key = name();
      if (!key) return std::nullopt;
      if (e.attribute(*key)) return fail("duplicate attribute `" + *key + "`");
      spaces();
      if (i_ >= s_.size() || s_[i_] != '=') return fail("expected `=`");
      ++i_;
      spaces();
      std::optional<std::string> value = attributeValue();
      if (!value) return std::nullopt;
      e.attributes.emplace_back(*key, *value);
    }
    std::string text;
    for (;;) {
      if (i_ >= s_.size()) return fail("unclosed `<" + e.name + ">`");
      if (s_.compare(i_, 4, "<!--") == 0) {
        if (!comment()) return std::nullopt;
      } else if (s_.compare(i_, 2, "</") == 0) {
        i_ += 2;
        std::optional<std::string> close = name();
        if (!close) return std::nullopt;
        if (*close != e.name) return fail("`</" + *close + ">` closes `<" + e.name + ">`");
        spaces();
        if (i_ >= s_.size() || s_[i_] != '>') return fail("expected `>`");
        ++i_;
        return e;
      } else if (s_[i_] == '<') {
        std::optional<XmlElement> child = element(depth + 1);
        if (!child) return std::nullopt;
        e.children.push_back(std::move(*child));
      } else if (s_[i_] == '&') {
        if (!entity(text)) return std::nullopt;
      } else {
        if (s_[i_] == '>') return fail("unescaped `>` in text");
        text += s_[i_++];
      }
    }
  }

  const std::string& s_;
  size_t i_ = 0;
  std::string error_;
};

// ---------------------------------------------- the BT.CPP document checks

/// BT.CPP v4's built-in nodes and the attributes each accepts.
const std::map<std::string, std::set<std::string>>& builtins() {
  static const std::map<std::string, std::set<std::string>> nodes = {
      {"Sequence", {}},
      {"SequenceWithMemory", {}},
      {"ReactiveSequence", {}},
      {"Fallback", {}},
      {"ReactiveFallback", {}},
      {"Parallel", {"success_count", "failure_count"}},
      {"ParallelAll", {"max_failures"}},
      {"IfThenElse", {}},
      {"WhileDoElse", {}},
      {"Inverter", {}},
      {"ForceSuccess", {}},
      {"ForceFailure", {}},
      {"Repeat", {"num_cycles"}},
      {"RetryUntilSuccessful", {"num_attempts"}},
      {"KeepRunningUntilFailure", {}},
      {"Timeout", {"msec"}},
      {"Delay", {"delay_msec"}},
      {"RunOnce", {"then_skip"}},
      {"Script", {"code"}},
      {"ScriptCondition", {"code"}},
      {"SetBlackboard", {"value", "output_key"}},
      {"Sleep", {"msec"}},
      {"AlwaysSuccess", {}},
      {"AlwaysFailure", {}},
      {"SubTree", {"ID", "_autoremap"}},
  };
  return nodes;
}

/// How many element children a node may have: decorators one, leaves none.
std::pair<size_t, size_t> childCount(const std::string& category, const std::string& node) {
  static const std::set<std::string> decorators = {"Inverter",
                                                   "ForceSuccess",
                                                   "ForceFailure",
                                                   "Repeat",
                                                   "RetryUntilSuccessful",
                                                   "KeepRunningUntilFailure",
                                                   "Timeout",
                                                   "Delay",
                                                   "RunOnce"};
  static const std::set<std::string> leaves = {"Script", "ScriptCondition", "SetBlackboard",
                                               "Sleep",  "AlwaysSuccess",   "AlwaysFailure",
                                               "SubTree"};
  if (node == "IfThenElse" || node == "WhileDoElse") return {2, 3};
  if (decorators.count(node) || category == "Decorator") return {1, 1};
  if (leaves.count(node) || category == "Action" || category == "Condition") return {0, 0};
  return {1, SIZE_MAX};
}

struct ModelEntry {
  std::string category;
  std::set<std::string> ports;
};

/// Every problem found in one document; empty when it is fine.
std::vector<std::string> checkDocument(const std::string& xml) {
  std::vector<std::string> problems;
  XmlReader reader(xml);
  std::optional<XmlElement> root = reader.parse();
  if (!root) return {"not well-formed: " + reader.error()};
  if (root->name != "root") problems.push_back("the root element is <" + root->name + ">");
  const std::string* format = root->attribute("BTCPP_format");
  if (!format || *format != "4") problems.push_back("no BTCPP_format=\"4\"");

  std::map<std::string, ModelEntry> model;
  std::set<std::string> trees;
  int models = 0;
  for (const XmlElement& c : root->children) {
    if (c.name == "BehaviorTree") {
      const std::string* id = c.attribute("ID");
      if (!id)
        problems.push_back("a BehaviorTree without ID");
      else if (!trees.insert(*id).second)
        problems.push_back("BehaviorTree " + *id + " twice");
      if (c.children.size() != 1) problems.push_back("BehaviorTree without exactly one root");
    } else if (c.name == "TreeNodesModel") {
      ++models;
      for (const XmlElement& m : c.children) {
        const std::string* id = m.attribute("ID");
        if (!id) {
          problems.push_back("a model entry without ID");
          continue;
        }
        ModelEntry entry{m.name, {}};
        for (const XmlElement& p : m.children) {
          if (p.name == "MetadataFields") continue;
          const std::string* port = p.attribute("name");
          if ((p.name != "input_port" && p.name != "output_port" && p.name != "inout_port") ||
              !port) {
            problems.push_back("bad port declaration <" + p.name + "> in " + *id);
            continue;
          }
          entry.ports.insert(*port);
        }
        std::string key = (m.name == "SubTree" ? "SubTree:" : "") + *id;
        if (!model.emplace(key, entry).second) problems.push_back(*id + " declared twice");
      }
    } else {
      problems.push_back("unexpected <" + c.name + "> under <root>");
    }
  }
  if (models != 1) problems.push_back("not exactly one TreeNodesModel");
  const std::string* main = root->attribute("main_tree_to_execute");
  if (!main || !trees.count(*main)) problems.push_back("main_tree_to_execute names no tree");

  auto checkNode = [&](const XmlElement& e, auto& self) -> void {
    auto builtin = builtins().find(e.name);
    const ModelEntry* declared = nullptr;
    if (auto it = model.find(e.name); it != model.end()) declared = &it->second;
    if (builtin == builtins().end() && !declared) {
      problems.push_back("<" + e.name + "> is neither a BT.CPP built-in nor declared");
    }
    std::set<std::string> allowed = {"name", "_description"};
    if (builtin != builtins().end()) allowed.insert(builtin->second.begin(), builtin->second.end());
    if (declared) allowed.insert(declared->ports.begin(), declared->ports.end());
    if (e.name == "SubTree") {
      const std::string* id = e.attribute("ID");
      if (!id || !trees.count(*id)) {
        problems.push_back("SubTree refers to no BehaviorTree");
      } else if (auto it = model.find("SubTree:" + *id); it != model.end()) {
        allowed.insert(it->second.ports.begin(), it->second.ports.end());
      } else {
        problems.push_back("SubTree " + *id + " is not declared in the model");
      }
    }
    for (const auto& [key, value] : e.attributes) {
      if (!allowed.count(key)) problems.push_back("<" + e.name + "> has no port `" + key + "`");
    }
    auto [least, most] = childCount(declared ? declared->category : "", e.name);
    if (e.children.size() < least || e.children.size() > most) {
      problems.push_back("<" + e.name + "> has " + std::to_string(e.children.size()) + " children");
    }
    for (const XmlElement& c : e.children) self(c, self);
  };
  for (const XmlElement& c : root->children) {
    if (c.name != "BehaviorTree") continue;
    for (const XmlElement& n : c.children) checkNode(n, checkNode);
  }
  return problems;
}

std::string join(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& l : lines) out += "  " + l + "\n";
  return out;
}

// ------------------------------------------------------------ the programs

/// `examples/*/*.task` (as tests/examples checks them; programs further down
/// need node manifests built with them), `tests/compiler/golden/split/*.task`, and
/// the exporter's own goldens, whose expressions need escaping.
std::vector<std::filesystem::path> programs() {
  namespace fs = std::filesystem;
  std::vector<fs::path> out;
  fs::path source(CANOPY_SOURCE_DIR);
  auto tasksIn = [&out](const fs::path& dir) {
    for (const auto& e : fs::directory_iterator(dir)) {
      if (e.path().extension() == ".task") out.push_back(e.path());
    }
  };
  for (const auto& e : fs::directory_iterator(source / "examples")) {
    if (e.is_directory()) tasksIn(e.path());
  }
  tasksIn(source / "tests" / "compiler" / "golden" / "split");
  tasksIn(source / "tests" / "compiler" / "golden" / "btcpp-xml");
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<canopy::btcpp::HostDocument> exportFile(const std::filesystem::path& path) {
  canopy::Compilation c;
  EXPECT_TRUE(c.parseFile(path.string())) << c.ioError();
  const canopy::split::SplitProgram* program = c.split();
  EXPECT_FALSE(c.diags().hasErrors()) << path;
  if (!program) {
    ADD_FAILURE() << path << " has no split program";
    return {};
  }
  return canopy::btcpp::exportBtcppXml(*program);
}

TEST(BtcppXml, EveryProgramExportsCheckedDocuments) {
  std::vector<std::filesystem::path> files = programs();
  ASSERT_GE(files.size(), 8u) << "examples/ and tests/compiler/golden/split/ hold the programs";
  for (const auto& file : files) {
    std::vector<canopy::btcpp::HostDocument> docs = exportFile(file);
    EXPECT_FALSE(docs.empty()) << file;
    for (const canopy::btcpp::HostDocument& d : docs) {
      std::vector<std::string> problems = checkDocument(d.xml);
      EXPECT_TRUE(problems.empty()) << file << ", host " << d.host << ":\n"
                                    << join(problems) << d.xml;
    }
  }
}

TEST(BtcppXml, OutputIsDeterministic) {
  for (const auto& file : programs()) {
    std::vector<canopy::btcpp::HostDocument> a = exportFile(file), b = exportFile(file);
    ASSERT_EQ(a.size(), b.size()) << file;
    for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].xml, b[i].xml) << file;
  }
}

TEST(BtcppXml, EscapesMarkupInAttributes) {
  EXPECT_EQ(canopy::btcpp::xmlEscape("a < b && c > \"d\" 'e'\n"),
            "a &lt; b &amp;&amp; c &gt; &quot;d&quot; &apos;e&apos;&#10;");
}

// ------------------------------------------- the checker rejects breakage

const char* const kGood = R"(<?xml version="1.0" encoding="UTF-8"?>
<!-- fine -->
<root BTCPP_format="4" main_tree_to_execute="T">
  <BehaviorTree ID="T">
    <Sequence>
      <ScriptCondition code="a &lt; 1 &amp;&amp; b"/>
      <Go goal="1;2;3"/>
      <SubTree ID="S" x="{y}"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="S">
    <AlwaysSuccess/>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="Go"><input_port name="goal" type="Pose2D">where</input_port></Action>
    <SubTree ID="S"><input_port name="x"/></SubTree>
  </TreeNodesModel>
</root>
)";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(BtcppXmlChecker, AcceptsAGoodDocument) {
  EXPECT_TRUE(checkDocument(kGood).empty()) << join(checkDocument(kGood));
}

TEST(BtcppXmlChecker, RejectsBrokenDocuments) {
  const std::vector<std::pair<std::string, std::string>> breakages = {
      {"a &lt; 1", "a < 1"},                             // `<` in an attribute
      {"&amp;&amp; b", "&& b"},                          // bare `&`
      {"goal=\"1;2;3\"", "goal=1"},                      // unquoted attribute
      {"    </Sequence>\n", ""},                         // unbalanced
      {"<!-- fine -->", "<!-- not -- fine -->"},         // `--` in a comment
      {"</root>\n", "</root>\n<root/>\n"},               // two roots
      {"<Go goal", "<Went goal"},                        // undeclared node
      {"goal=\"1;2;3\"", "goal=\"1;2;3\" speed=\"1\""},  // undeclared port
      {"x=\"{y}\"", "z=\"{y}\""},                        // undeclared subtree port
      {"<SubTree ID=\"S\" x", "<SubTree ID=\"Q\" x"},    // subtree without a tree
      {"main_tree_to_execute=\"T\"", "main_tree_to_execute=\"U\""},
      {"BTCPP_format=\"4\"", "BTCPP_format=\"3\""},
      {"<AlwaysSuccess/>", "<AlwaysSuccess><AlwaysFailure/></AlwaysSuccess>"},  // leaf child
  };
  for (const auto& [from, to] : breakages) {
    EXPECT_FALSE(checkDocument(replaced(kGood, from, to)).empty()) << from << " -> " << to;
  }
}

TEST(BtcppXmlChecker, RejectsAnExportWithoutItsModel) {
  std::vector<canopy::btcpp::HostDocument> docs =
      exportFile(std::filesystem::path(CANOPY_SOURCE_DIR) / "examples/patrol/patrol.task");
  ASSERT_FALSE(docs.empty());
  std::string xml = docs[1].xml;  // r1: servers, subtrees and Nav2 nodes
  size_t begin = xml.find("  <TreeNodesModel>");
  size_t end = xml.find("</TreeNodesModel>");
  ASSERT_NE(begin, std::string::npos);
  xml.replace(begin, end - begin, "  <TreeNodesModel>\n  ");
  EXPECT_FALSE(checkDocument(xml).empty());
}

}  // namespace

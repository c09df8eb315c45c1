// One constant, one value: a table of constant expressions goes through every emitter — the
// split text (`--emit=split`), the BehaviorTree.CPP export (`--emit=btcpp-xml`) and the
// bundle's tree — and each must show the value the runtime would compute. Expressions whose
// evaluation fails the node at run time must stay unfolded in all three.

#include "canopy/compiler/sema/constant_folding.h"

#include <gtest/gtest.h>
#include <libxml/parser.h>
#include <libxml/tree.h>

#include <cctype>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "canopy/compiler/compilation.h"
#include "canopy/compiler/emit/btcpp_xml.h"
#include "canopy/compiler/emit/split_printer.h"
#include "canopy/compiler/lower/bundle_writer.h"
#include "canopy/format/tree_format.h"

namespace canopy {
namespace {

struct Row {
  const char* type;    ///< bool, int, float, string, duration
  const char* expr;    ///< a constant expression of that type
  const char* canopy;  ///< its value in canopy's syntax (the split text, the bundle's value)
  const char* btcpp;   ///< its value as the BT.CPP port string
};

const std::vector<Row>& table() {
  static const std::vector<Row> kRows = {
      // Integers compare exactly, not through double (2^53 + 1 is no double).
      {"bool", "9007199254740993 == 9007199254740992", "false", "false"},
      {"bool", "9007199254740993 > 9007199254740992", "true", "true"},
      {"bool", "9007199254740993 != 9007199254740992", "true", "true"},
      {"int", "9223372036854775807 - 1", "9223372036854775806", "9223372036854775806"},
      {"int", "-7 / 2", "-3", "-3"},
      {"int", "-7 % 2", "-1", "-1"},
      {"int", "(-9223372036854775807 - 1) % -1", "0", "0"},
      {"int", "abs(-5) + min(3, -4) + max(2, 1)", "3", "3"},
      // An int meeting a float is a float; floats are IEEE doubles.
      {"float", "1 / 2.0", "0.5", "0.5"},
      {"float", "0.1 + 0.2", "0.30000000000000004", "0.30000000000000004"},
      {"float", "max(1, 2.5)", "2.5", "2.5"},
      {"bool", "9007199254740993 == 9007199254740992.0", "true", "true"},
      {"float", "Pose2D(1, 2, 3).y", "2.0", "2.0"},
      // Durations are integer nanoseconds.
      // (as doubles, these two nanosecond counts are one number)
      {"bool", "9007199254741013us == 9007199254741014us", "false", "false"},
      {"bool", "1s + 1us > 1s", "true", "true"},
      {"duration", "1s + 500ms", "1500ms", "1500"},
      {"duration", "2 * 250ms", "500ms", "500"},
      {"duration", "1s / 4", "250ms", "250"},
      // Strings: bytes, compared bytewise.
      {"int", "len(\"h\xc3\xa9llo\")", "6", "6"},
      {"int", "len([1, 2, 3])", "3", "3"},
      {"int", "[10, 20, 30][1]", "20", "20"},
      {"string", "\"a\" + \"b\"", "\"ab\"", "ab"},
      {"bool", "\"abc\" < \"abd\"", "true", "true"},
  };
  return kRows;
}

/// Conditions that fail the node at run time (docs/semantics.md): never folded.
const std::vector<const char*>& failing() {
  static const std::vector<const char*> kConditions = {
      "(-9223372036854775807 - 1) / -1 == 0",
      "1 % 0 == 0",
      "1 / 0 == 0",
      "1.0 / 0.0 > 0.0",
      "9223372036854775807 + 1 > 0",
      "-(-9223372036854775807 - 1) > 0",
      "abs(-9223372036854775807 - 1) > 0",
  };
  return kConditions;
}

std::string programText() {
  std::string out =
      "fleet { planner tpu; }\naction ShowBool(in v: bool);\naction ShowInt(in v: int);\naction "
      "ShowFloat(in v: "
      "float);\naction ShowString(in v: string);\naction ShowDuration(in v: duration);\n";
  for (std::size_t i = 0; i < table().size(); ++i) {
    out += "const c" + std::to_string(i) + ": " + table()[i].type + " = " + table()[i].expr + ";\n";
  }
  out += "tree main() {\n  sequence {\n";
  for (std::size_t i = 0; i < table().size(); ++i) {
    std::string type = table()[i].type;
    type[0] = static_cast<char>(std::toupper(type[0]));
    out += "    Show" + type + "(v = c" + std::to_string(i) + ");\n";
  }
  for (const char* f : failing()) out += std::string("    check ") + f + ";\n";
  return out + "  }\n}\n";
}

struct Emitted {
  std::vector<std::string> split;   ///< per row: what the split text says the constant is
  std::vector<std::string> btcpp;   ///< per row: the `v` attribute
  std::vector<std::string> bundle;  ///< per row: the port's constant in canopy syntax
  std::string split_text, xml, tree;
};

Constant constantOf(const format::Value& v) {
  if (const bool* b = v.get<bool>()) return Constant::ofBool(*b);
  if (const auto* i = v.get<std::int64_t>()) return Constant::ofInt(*i);
  if (const auto* f = v.get<double>()) return Constant::ofFloat(*f);
  if (const auto* s = v.get<std::string>()) return Constant::ofString(*s);
  if (const auto* d = v.get<format::Duration>()) return Constant::ofDuration(d->count());
  ADD_FAILURE() << "unexpected port value";
  return {};
}

void collectShows(const xmlNode* node, std::vector<std::string>& out) {
  for (const xmlNode* n = node; n; n = n->next) {
    if (n->type != XML_ELEMENT_NODE) continue;
    const std::string name = reinterpret_cast<const char*>(n->name);
    if (name.rfind("Show", 0) == 0) {
      xmlChar* v = xmlGetProp(n, reinterpret_cast<const xmlChar*>("v"));
      out.emplace_back(v ? reinterpret_cast<const char*>(v) : "<none>");
      xmlFree(v);
    } else if (name != "TreeNodesModel") {
      collectShows(n->children, out);
    }
  }
}

Emitted emitAll() {
  Emitted out;
  Compilation c;
  c.parseText("fold.task", programText());
  const split::SplitProgram* program = c.split();
  std::ostringstream diags;
  c.diags().printText(diags, {});
  EXPECT_FALSE(c.diags().hasErrors()) << diags.str() << programText();
  if (!program) return out;

  std::ostringstream text;
  split::printSplit(text, *program, c.sources());
  out.split_text = text.str();
  std::istringstream lines(out.split_text);
  for (std::string line; std::getline(lines, line);) {
    if (line.find("Action Show") == std::string::npos) continue;
    const std::size_t at = line.find(" (= ");
    out.split.push_back(at == std::string::npos ? "<unfolded>"
                                                : line.substr(at + 4, line.rfind("))") - at - 4));
  }

  std::vector<btcpp::HostDocument> docs = btcpp::exportBtcppXml(*program);
  EXPECT_EQ(docs.size(), 1u);
  if (docs.empty()) return out;
  out.xml = docs[0].xml;
  std::unique_ptr<xmlDoc, void (*)(xmlDoc*)> doc(
      xmlReadMemory(out.xml.data(), static_cast<int>(out.xml.size()), "fold.xml", nullptr,
                    XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING),
      xmlFreeDoc);
  EXPECT_TRUE(doc) << out.xml;
  if (doc) collectShows(xmlDocGetRootElement(doc.get()), out.btcpp);

  lower::Bundle bundle = lower::buildBundle(c, *program);
  EXPECT_TRUE(bundle.problems.empty()) << lower::describeProblems(bundle, c.sources());
  for (const auto& [path, bytes] : bundle.files) {
    if (path.rfind("hosts/", 0) == 0) out.tree = bytes;
  }
  const format::TreeSpec spec = format::readTree(out.tree);
  for (const format::NodeSpec& n : spec.nodes) {
    if (n.kind != format::NodeKind::UserNode || n.userType().rfind("Show", 0) != 0) continue;
    EXPECT_EQ(n.ports().size(), 1u);
    const format::PortBinding& p = n.ports().at(0);
    out.bundle.push_back(p.slot >= 0 ? "<slot>" : constantText(constantOf(p.constant)));
  }
  return out;
}

TEST(ConstantFolding, EveryEmitterShowsTheValueTheRuntimeComputes) {
  const Emitted e = emitAll();
  ASSERT_EQ(e.split.size(), table().size()) << e.split_text;
  ASSERT_EQ(e.btcpp.size(), table().size()) << e.xml;
  ASSERT_EQ(e.bundle.size(), table().size()) << e.tree;
  for (std::size_t i = 0; i < table().size(); ++i) {
    const Row& r = table()[i];
    EXPECT_EQ(e.split[i], r.canopy) << "--emit=split: " << r.expr;
    EXPECT_EQ(e.btcpp[i], r.btcpp) << "--emit=btcpp-xml: " << r.expr;
    EXPECT_EQ(e.bundle[i], r.canopy) << "bundle: " << r.expr;
  }
}

TEST(ConstantFolding, WhatFailsAtRunTimeStaysUnfoldedEverywhere) {
  const Emitted e = emitAll();
  for (const char* f : failing()) {
    const std::string check = std::string("Check(") + f;
    const std::size_t at = e.split_text.find(check);
    ASSERT_NE(at, std::string::npos) << f << "\n" << e.split_text;
    EXPECT_EQ(e.split_text.compare(at + check.size(), 2, ")\n"), 0)
        << "--emit=split folds " << f << "\n"
        << e.split_text;
  }
  // The export keeps each as a script the node evaluates, never a constant outcome.
  EXPECT_EQ(e.xml.find("<ScriptCondition code=\"true\""), std::string::npos) << e.xml;
  EXPECT_EQ(e.xml.find("<ScriptCondition code=\"false\""), std::string::npos) << e.xml;
  // The bundle evaluates each condition: no condition is a pushed constant alone.
  const format::TreeSpec spec = format::readTree(e.tree);
  std::size_t conditions = 0;
  for (const format::NodeSpec& n : spec.nodes) {
    if (n.kind != format::NodeKind::Condition) continue;
    ++conditions;
    const format::Expression& x = spec.expressions.at(static_cast<std::size_t>(n.expression));
    EXPECT_GT(x.code.size(), 1u) << x.source;
  }
  EXPECT_EQ(conditions, failing().size()) << e.tree;
}

}  // namespace
}  // namespace canopy

// `--emit=btcpp-xml`: every example and split golden program exports, for
// each host, a document libxml2 reads as well-formed XML, whose trees use
// only BT.CPP or Nav2 nodes (with the ports their providedPorts() declare,
// and the attributes whose defaults differ from canopy's meaning) or nodes
// its TreeNodesModel declares, with declared ports only. The checker is
// strict on purpose; the tests at the bottom feed it broken documents.

#include "canopy/compiler/emit/btcpp_xml.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <libxml/parser.h>
#include <libxml/tree.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "canopy/compiler/compilation.h"
#include "canopy/format/xml.h"

namespace {

// ------------------------------------------------------------- the XML parser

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

XmlElement elementOf(const xmlNode* node) {
  XmlElement e;
  e.name = reinterpret_cast<const char*>(node->name);
  for (const xmlAttr* a = node->properties; a; a = a->next) {
    xmlChar* value = xmlNodeGetContent(reinterpret_cast<const xmlNode*>(a));
    e.attributes.emplace_back(reinterpret_cast<const char*>(a->name),
                              value ? reinterpret_cast<const char*>(value) : "");
    xmlFree(value);
  }
  for (const xmlNode* c = node->children; c; c = c->next) {
    if (c->type == XML_ELEMENT_NODE) e.children.push_back(elementOf(c));
  }
  return e;
}

/// The document's root element, as libxml2 (a conforming, non-validating parser) reads it, or
/// why it is not well-formed XML.
std::optional<XmlElement> parseXml(const std::string& text, std::string& error) {
  std::unique_ptr<xmlDoc, void (*)(xmlDoc*)> doc(
      xmlReadMemory(text.data(), static_cast<int>(text.size()), "export.xml", nullptr,
                    XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING),
      xmlFreeDoc);
  if (!doc) {
    const xmlError* e = xmlGetLastError();
    error = e && e->message ? fmt::format("line {}: {}", e->line, e->message) : "unreadable";
    return std::nullopt;
  }
  return elementOf(xmlDocGetRootElement(doc.get()));
}

// ---------------------------------------------- the BT.CPP document checks

/// A node type the export writes without declaring it as its own: its ports, as BT.CPP 4.10's
/// or Nav2's providedPorts() declare them, and the attributes canopy must always write because
/// the port's default is not canopy's meaning.
struct KnownNode {
  std::set<std::string> ports;
  std::map<std::string, std::string> written;
};

/// BehaviorTree.CPP 4.10 (include/behaviortree_cpp/{controls,decorators,actions}/*.h) and Nav2
/// (nav2_behavior_tree/include/nav2_behavior_tree/plugins/{control,decorator}/*.hpp, rolling).
const std::map<std::string, KnownNode>& knownNodes() {
  static const std::map<std::string, KnownNode> kNodes = {
      {"Sequence", {}},
      {"SequenceWithMemory", {}},
      {"ReactiveSequence", {}},
      {"Fallback", {}},
      {"ReactiveFallback", {}},
      {"Parallel", {{"success_count", "failure_count"}, {}}},
      {"ParallelAll", {{"max_failures"}, {}}},
      {"IfThenElse", {}},
      {"WhileDoElse", {}},
      {"Inverter", {}},
      {"ForceSuccess", {}},
      {"ForceFailure", {}},
      {"Repeat", {{"num_cycles"}, {}}},
      {"RetryUntilSuccessful", {{"num_attempts"}, {}}},
      {"KeepRunningUntilFailure", {}},
      {"Timeout", {{"msec"}, {}}},
      {"Delay", {{"delay_msec"}, {}}},
      {"RunOnce", {{"then_skip"}, {{"then_skip", "true"}}}},
      {"Script", {{"code"}, {}}},
      {"ScriptCondition", {{"code"}, {}}},
      {"SetBlackboard", {{"value", "output_key"}, {}}},
      {"Sleep", {{"msec"}, {}}},
      {"AlwaysSuccess", {}},
      {"AlwaysFailure", {}},
      {"SubTree", {{"ID", "_autoremap"}, {}}},
      // Nav2: declared in the export's model, with these ports.
      {"PipelineSequence", {}},
      {"RoundRobin", {{"wrap_around"}, {{"wrap_around", "true"}}}},
      {"RecoveryNode", {{"number_of_retries"}, {}}},
      {"RateController", {{"hz"}, {}}},
  };
  return kNodes;
}

/// How many element children a node may have: decorators one, leaves none.
std::pair<std::size_t, std::size_t> childCount(const std::string& category,
                                               const std::string& node) {
  static const std::set<std::string> kDecorators = {"Inverter",
                                                    "ForceSuccess",
                                                    "ForceFailure",
                                                    "Repeat",
                                                    "RetryUntilSuccessful",
                                                    "KeepRunningUntilFailure",
                                                    "Timeout",
                                                    "Delay",
                                                    "RunOnce"};
  static const std::set<std::string> kLeaves = {"Script", "ScriptCondition", "SetBlackboard",
                                                "Sleep",  "AlwaysSuccess",   "AlwaysFailure",
                                                "SubTree"};
  if (node == "IfThenElse" || node == "WhileDoElse") return {2, 3};
  if (kDecorators.count(node) || category == "Decorator") return {1, 1};
  if (kLeaves.count(node) || category == "Action" || category == "Condition") return {0, 0};
  return {1, SIZE_MAX};
}

struct ModelEntry {
  std::string category;
  std::set<std::string> ports;
};

/// Every problem found in one document; empty when it is fine.
std::vector<std::string> checkDocument(const std::string& xml) {
  std::vector<std::string> problems;
  std::string error;
  std::optional<XmlElement> root = parseXml(xml, error);
  if (!root) return {"not well-formed: " + error};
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

  auto check_node = [&](const XmlElement& e, auto& self) -> void {
    auto known = knownNodes().find(e.name);
    const ModelEntry* declared = nullptr;
    if (auto it = model.find(e.name); it != model.end()) declared = &it->second;
    if (known == knownNodes().end() && !declared) {
      problems.push_back("<" + e.name + "> is neither a BT.CPP or Nav2 node nor declared");
    }
    std::set<std::string> allowed = {"name", "_description"};
    if (known != knownNodes().end()) {
      allowed.insert(known->second.ports.begin(), known->second.ports.end());
      if (declared && declared->ports != known->second.ports) {
        problems.push_back("the model declares " + e.name + " with other ports than it has");
      }
      for (const auto& [key, value] : known->second.written) {
        const std::string* given = e.attribute(key);
        if (!given || *given != value) {
          problems.push_back("<" + e.name + "> needs " + key + "=\"" + value + "\"");
        }
      }
    } else if (declared) {
      allowed.insert(declared->ports.begin(), declared->ports.end());
    }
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
    for (const XmlElement& n : c.children) check_node(n, check_node);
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
  auto tasks_in = [&out](const fs::path& dir) {
    for (const auto& e : fs::directory_iterator(dir)) {
      if (e.path().extension() == ".task") out.push_back(e.path());
    }
  };
  for (const auto& e : fs::directory_iterator(source / "examples")) {
    if (e.is_directory()) tasks_in(e.path());
  }
  tasks_in(source / "tests" / "compiler" / "golden" / "split");
  tasks_in(source / "tests" / "compiler" / "golden" / "btcpp-xml");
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
    for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].xml, b[i].xml) << file;
  }
}

TEST(BtcppXml, EscapesMarkupInAttributes) {
  EXPECT_EQ(canopy::format::xmlEscape("a < b && c > \"d\" 'e'\n"),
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
      <RoundRobin wrap_around="true"><AlwaysSuccess/></RoundRobin>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="S">
    <AlwaysSuccess/>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="Go"><input_port name="goal" type="Pose2D">where</input_port></Action>
    <SubTree ID="S"><input_port name="x"/></SubTree>
    <Control ID="RoundRobin"><input_port name="wrap_around" type="bool" default="false"/></Control>
  </TreeNodesModel>
</root>
)";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  std::size_t at = text.find(from);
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
      {"<AlwaysSuccess/>\n  </BehaviorTree>",
       "<AlwaysSuccess><AlwaysFailure/></AlwaysSuccess>\n  </BehaviorTree>"},  // leaf child
      {"<RoundRobin wrap_around=\"true\">", "<RoundRobin>"},  // Nav2 stops after the last
      {"<input_port name=\"wrap_around\" type=\"bool\" default=\"false\"/>", ""},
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
  std::size_t begin = xml.find("  <TreeNodesModel>");
  std::size_t end = xml.find("</TreeNodesModel>");
  ASSERT_NE(begin, std::string::npos);
  xml.replace(begin, end - begin, "  <TreeNodesModel>\n  ");
  EXPECT_FALSE(checkDocument(xml).empty());
}

}  // namespace

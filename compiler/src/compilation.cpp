#include "canopy/compiler/compilation.h"

#include <filesystem>
#include <nlohmann/json.hpp>

#include "canopy/compiler/split/split_pipeline.h"
#include "canopy/stdlib/modules.h"

namespace canopy {

namespace fs = std::filesystem;

namespace {

std::string canonicalKey(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::path(path), ec);
  return ec ? path : p.string();
}

/// The display path of a standard-library module: `std.nav` -> `std/nav.task`.
std::string stdPath(std::string_view name) {
  std::string p(name);
  for (char& c : p) {
    if (c == '.') c = '/';
  }
  return p + ".task";
}

}  // namespace

Compilation::Compilation(CompileOptions options) : options_(std::move(options)), diags_(sources_) {}

void Compilation::loadPrelude() {
  if (!modules_.empty()) return;
  const stdlib::Module* core = stdlib::findModule("std.core");
  if (core) load(stdPath(core->name), std::string(core->source)), loadedKeys_.back() = "std.core";
  loadManifests();
}

size_t Compilation::load(const std::string& path, std::string text) {
  FileId id = sources_.add(path, std::move(text));
  modules_.push_back(parseModule(sources_.file(id), diags_, options_.parse));
  loadedKeys_.push_back(canonicalKey(path));
  return modules_.size() - 1;
}

bool Compilation::parseFile(const std::string& path) {
  std::string text;
  if (!readFile(path, text, ioError_)) {
    ioError_ = "cannot read `" + path + "`: " + ioError_;
    return false;
  }
  parseText(path, std::move(text));
  return true;
}

void Compilation::parseText(const std::string& path, std::string text) {
  loadPrelude();
  rootIndex_ = load(path, std::move(text));
  // Imports are resolved breadth-first; `modules_` grows while we walk it.
  for (size_t i = 0; i < modules_.size(); ++i) resolveImports(i);
}

void Compilation::resolveImports(size_t moduleIndex) {
  ast::Module& module = *modules_[moduleIndex];
  std::string dir = fs::path(sources_.file(module.file).path()).parent_path().string();
  for (ast::DeclPtr& decl : module.decls) {
    if (decl->kind != ast::DeclKind::Import) continue;
    auto& imp = decl->as<ast::ImportDecl>();
    std::string key, path, text;
    if (imp.isFile) {
      path = dir.empty() ? imp.target : (fs::path(dir) / imp.target).string();
      key = canonicalKey(path);
    } else {
      key = imp.target;
    }
    auto seen = std::find(loadedKeys_.begin(), loadedKeys_.end(), key);
    if (seen != loadedKeys_.end()) {
      imp.resolved = modules_[static_cast<size_t>(seen - loadedKeys_.begin())]->file;
      continue;
    }
    if (imp.isFile) {
      std::string error;
      if (!readFile(path, text, error)) {
        diags_.report(DiagCode::E0008, imp.targetRange, "cannot read `{}`: {}", imp.target, error);
        continue;
      }
    } else {
      const stdlib::Module* m = stdlib::findModule(imp.target);
      if (!m) {
        std::vector<std::string> names;
        for (const stdlib::Module& s : stdlib::modules()) names.emplace_back(s.name);
        auto& d = diags_.report(DiagCode::E0104, imp.targetRange,
                                "there is no standard-library module `{}`", imp.target);
        if (std::string near = closestMatch(imp.target, names); !near.empty()) {
          d.notes.push_back({{}, fmt::format("did you mean `{}`?", near)});
        }
        continue;
      }
      path = stdPath(m->name);
      text = std::string(m->source);
    }
    size_t index = load(path, std::move(text));
    loadedKeys_.back() = key;
    imp.resolved = modules_[index]->file;
  }
}

namespace {

/// A manifest type (the runtime's tree-format names) as .task source.
std::string manifestType(const nlohmann::json& port) {
  std::string type = port.value("type", "");
  bool array = type.ends_with("[]");
  if (array) type.resize(type.size() - 2);
  if (type == "pose") type = "Pose2D";
  if (type == "opaque") type = port.value("opaque_type", "opaque");
  return array ? type + "[]" : type;
}

/// A manifest default value (JSON) as a .task literal; empty if it has none.
std::string manifestDefault(const nlohmann::json& port, const std::string& type) {
  if (!port.contains("default")) return {};
  const nlohmann::json& v = port["default"];
  if (type == "duration" && v.is_number_integer())
    return fmt::format("{}us", v.get<int64_t>() / 1000);
  if (type == "Pose2D" && v.is_object()) {
    return fmt::format("Pose2D({}, {}, {})", v.value("x", 0.0), v.value("y", 0.0),
                       v.value("yaw", 0.0));
  }
  if (type == "float" && v.is_number()) {
    std::string text = fmt::format("{}", v.get<double>());
    return text.find_first_of(".e") == std::string::npos ? text + ".0" : text;
  }
  // JSON's spelling of ints, bools and escaped strings is .task's too.
  if (v.is_number_integer() || v.is_boolean() || v.is_string()) return v.dump();
  return {};
}

}  // namespace

void Compilation::loadManifests() {
  // A manifest's nodes become declarations of a module of their own, written
  // in .task syntax, so that they are checked exactly like library nodes and
  // a bad type in a manifest is reported at its generated declaration.
  for (const std::string& path : options_.nodeManifests) {
    std::string text, error;
    if (!readFile(path, text, error)) {
      ioError_ = "cannot read node manifest `" + path + "`: " + error;
      continue;
    }
    nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
    if (j.is_discarded() || !j.is_object() || j.value("canopy_manifest", 0) != 1 ||
        !j.contains("nodes") || !j["nodes"].is_array()) {
      ioError_ = "`" + path +
                 "` is not a canopy node manifest of version 1 (write one with `canopy nodes`)";
      continue;
    }
    std::string source = "// Declared by the node manifest " + path + "\n";
    for (const nlohmann::json& n : j["nodes"]) {
      if (!n.is_object()) continue;
      std::string description = n.value("description", "");
      for (size_t at = 0; at < description.size();) {
        size_t nl = std::min(description.find('\n', at), description.size());
        source += "/// " + description.substr(at, nl - at) + "\n";
        at = nl + 1;
      }
      source += n.value("kind", "action") == "condition" ? "condition " : "action ";
      source += n.value("name", "?") + "(";
      std::string separator;
      for (const nlohmann::json& p : n.value("ports", nlohmann::json::array())) {
        if (!p.is_object()) continue;
        // .task has no in-out ports: an inout port is bound like an output.
        std::string direction = p.value("direction", "input") == "input" ? "in " : "out ";
        std::string type = manifestType(p);
        source += separator + direction + p.value("name", "?") + ": " + type;
        if (std::string d = manifestDefault(p, type); !d.empty() && direction == "in ") {
          source += " = " + d;
        }
        separator = ", ";
      }
      source += ")";
      std::string placement = n.value("placement", "any");
      if (placement != "any") source += " on " + placement;
      source += ";\n";
    }
    load(path + ".task", std::move(source));
    loadedKeys_.back() = canonicalKey(path);
  }
}

bool Compilation::check() {
  if (checked_) return !diags_.hasErrors();
  checked_ = true;
  if (diags_.hasErrors()) return false;
  program_ = analyze(modules(), root().file, diags_);
  if (!diags_.hasErrors() && program_->mainTree) {
    split::runSplitStages(*program_, diags_, split::SplitStage::CheckSplit);
  }
  return !diags_.hasErrors();
}

const split::SplitProgram* Compilation::split() {
  if (!split_ && check() && program_->mainTree) {
    split_ = split::runSplitStages(*program_, diags_, split::SplitStage::Split);
  }
  return split_.get();
}

std::vector<ast::Module*> Compilation::modules() const {
  std::vector<ast::Module*> out;
  for (const auto& m : modules_) out.push_back(m.get());
  return out;
}

}  // namespace canopy

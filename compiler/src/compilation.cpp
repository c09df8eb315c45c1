#include "canopy/compiler/compilation.h"

#include <filesystem>
#include <nlohmann/json.hpp>

#include "canopy/compiler/split/split_pipeline.h"
#include "canopy/format/duration.h"
#include "canopy/format/node_manifest.h"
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
  if (core) load(stdPath(core->name), std::string(core->source)), loaded_keys_.back() = "std.core";
  loadManifests();
}

std::size_t Compilation::load(const std::string& path, std::string text) {
  FileId id = sources_.add(path, std::move(text));
  modules_.push_back(parseModule(sources_.file(id), diags_, options_.parse));
  loaded_keys_.push_back(canonicalKey(path));
  return modules_.size() - 1;
}

bool Compilation::parseFile(const std::string& path) {
  std::string text;
  if (!readFile(path, text, io_error_)) {
    io_error_ = "cannot read `" + path + "`: " + io_error_;
    return false;
  }
  parseText(path, std::move(text));
  return true;
}

void Compilation::parseText(const std::string& path, std::string text) {
  loadPrelude();
  root_index_ = load(path, std::move(text));
  // Imports are resolved breadth-first; `modules_` grows while we walk it.
  for (std::size_t i = 0; i < modules_.size(); ++i) resolveImports(i);
}

void Compilation::resolveImports(std::size_t module_index) {
  ast::Module& module = *modules_[module_index];
  std::string dir = fs::path(sources_.file(module.file).path()).parent_path().string();
  for (ast::DeclPtr& decl : module.decls) {
    if (decl->kind != ast::DeclKind::Import) continue;
    auto& imp = decl->as<ast::ImportDecl>();
    std::string key, path, text;
    if (imp.is_file) {
      path = dir.empty() ? imp.target : (fs::path(dir) / imp.target).string();
      key = canonicalKey(path);
    } else {
      key = imp.target;
    }
    auto seen = std::find(loaded_keys_.begin(), loaded_keys_.end(), key);
    if (seen != loaded_keys_.end()) {
      imp.resolved = modules_[static_cast<std::size_t>(seen - loaded_keys_.begin())]->file;
      continue;
    }
    if (imp.is_file) {
      std::string error;
      if (!readFile(path, text, error)) {
        diags_.report(DiagCode::E0008, imp.target_range, "cannot read `{}`: {}", imp.target, error);
        continue;
      }
    } else {
      const stdlib::Module* m = stdlib::findModule(imp.target);
      if (!m) {
        std::vector<std::string> names;
        for (const stdlib::Module& s : stdlib::modules()) names.emplace_back(s.name);
        auto& d = diags_.report(DiagCode::E0104, imp.target_range,
                                "there is no standard-library module `{}`", imp.target);
        if (std::string near = closestMatch(imp.target, names); !near.empty()) {
          d.notes.push_back({{}, fmt::format("did you mean `{}`?", near)});
        }
        continue;
      }
      path = stdPath(m->name);
      text = std::string(m->source);
    }
    std::size_t index = load(path, std::move(text));
    loaded_keys_.back() = key;
    imp.resolved = modules_[index]->file;
  }
}

namespace {

/// A manifest port's type (the runtime's tree-format names) as .task source.
std::string manifestType(const format::ManifestPort& port) {
  if (port.type.base == format::BaseType::Opaque) return port.opaque_type;
  std::string type = port.type.base == format::BaseType::Pose2D
                         ? "Pose2D"
                         : format::typeName({port.type.base, false});
  return port.type.is_array ? type + "[]" : type;
}

/// A manifest port's default value as a .task literal; empty if it has none (or is an array).
std::string manifestDefault(const format::ManifestPort& port) {
  const format::Value& v = port.default_value;
  if (const auto* d = v.get<format::Duration>()) return format::formatDuration(*d);
  if (const auto* p = v.get<format::Pose2D>()) {
    return fmt::format("Pose2D({}, {}, {})", p->x, p->y, p->yaw);
  }
  if (const auto* f = v.get<double>()) {
    std::string text = fmt::format("{}", *f);
    return text.find_first_of(".e") == std::string::npos ? text + ".0" : text;
  }
  if (const auto* i = v.get<std::int64_t>()) return std::to_string(*i);
  if (const auto* b = v.get<bool>()) return *b ? "true" : "false";
  // JSON's escaped spelling of a string is .task's too.
  if (const auto* text = v.get<std::string>()) return nlohmann::json(*text).dump();
  return {};
}

/// The nodes of a manifest as declarations in .task syntax.
std::string manifestModule(const format::NodeManifest& manifest, const std::string& path) {
  std::string source = "// Declared by the node manifest " + path + "\n";
  for (const format::ManifestNode& n : manifest.nodes) {
    const std::string& description = n.description;
    for (std::size_t at = 0; at < description.size();) {
      std::size_t nl = std::min(description.find('\n', at), description.size());
      source += "/// " + description.substr(at, nl - at) + "\n";
      at = nl + 1;
    }
    source += n.kind == format::ManifestNode::Kind::Condition ? "condition " : "action ";
    source += n.name + "(";
    std::string separator;
    for (const format::ManifestPort& p : n.ports) {
      // .task has no in-out ports: an inout port is bound like an output.
      const bool input = p.direction == format::ManifestPort::Direction::Input;
      source += separator + (input ? "in " : "out ") + p.name + ": " + manifestType(p);
      if (std::string d = manifestDefault(p); !d.empty() && input) source += " = " + d;
      separator = ", ";
    }
    source += ")";
    switch (n.placement) {
      case format::ManifestNode::Placement::Any:
        break;
      case format::ManifestNode::Placement::Planner:
        source += " on planner";
        break;
      case format::ManifestNode::Placement::Robot:
        source += " on robot";
        break;
    }
    source += ";\n";
  }
  return source;
}

}  // namespace

void Compilation::loadManifests() {
  // A manifest's nodes become declarations of a module of their own, written
  // in .task syntax, so that they are checked exactly like library nodes and
  // a bad type in a manifest is reported at its generated declaration.
  for (const std::string& path : options_.node_manifests) {
    std::string text, error;
    if (!readFile(path, text, error)) {
      io_error_ = "cannot read node manifest `" + path + "`: " + error;
      continue;
    }
    std::string source;
    try {
      source = manifestModule(format::readNodeManifest(text, path), path);
    } catch (const format::NodeManifestError& e) {
      io_error_ = e.what();
      continue;
    }
    load(path + ".task", std::move(source));
    loaded_keys_.back() = canonicalKey(path);
  }
}

bool Compilation::check() {
  if (checked_) return !diags_.hasErrors();
  checked_ = true;
  if (diags_.hasErrors()) return false;
  program_ = analyze(modules(), root().file, diags_);
  if (!diags_.hasErrors() && program_->main_tree) {
    split::runSplitStages(*program_, diags_, split::SplitStage::CheckSplit);
  }
  return !diags_.hasErrors();
}

const split::SplitProgram* Compilation::split() {
  if (!split_ && check() && program_->main_tree) {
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

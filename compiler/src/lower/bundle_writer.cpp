#include "canopy/compiler/lower/bundle_writer.h"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>

#include "canopy/compiler/lower/tree_lowering.h"
#include "canopy/format/bundle.h"
#include "canopy/format/tree_format.h"
#include "canopy/stdlib/modules.h"

namespace canopy::lower {

namespace {

format::BundleField field(const split::Field& f, SourceRange at) {
  if (f.type.kind == TypeKind::Opaque) {
    // SplitChecks (E0402) keeps opaque variables on one host; the split never sends one.
    throw LoweringError(at, fmt::format("internal error: opaque value `{}: {}` in a channel",
                                        f.name, f.type.str()));
  }
  format::BundleField out;
  out.name = f.name;
  out.type = runtimeType(f.type, at);
  return out;
}

/// Whether `f` is an embedded standard module (`std/nav.task` holding std.nav's text).
bool isStdModule(const SourceFile& f) {
  if (!f.path().starts_with("std/") || !f.path().ends_with(".task")) return false;
  std::string name = f.path().substr(0, f.path().size() - 5);
  for (char& c : name) {
    if (c == '/') c = '.';
  }
  const stdlib::Module* m = stdlib::findModule(name);
  return m && m->source == f.text();
}

/// A source's path as the manifest records it: relative to the root file's directory, with
/// `/` separators, so the bundle's bytes do not depend on where it was compiled from. Standard
/// modules keep their `std/<name>.task`.
std::string manifestPath(const SourceFile& f, const std::filesystem::path& root_dir) {
  if (isStdModule(f)) return f.path();
  std::error_code ec;
  const std::filesystem::path rel = std::filesystem::relative(f.path(), root_dir, ec);
  if (ec || rel.empty()) return std::filesystem::path(f.path()).filename().generic_string();
  return rel.generic_string();
}

format::Duration tickOf(std::int64_t ns) {
  return ns > 0 ? format::Duration{ns} : format::TreeSpec{}.tick_period;
}

}  // namespace

Bundle buildBundle(Compilation& compilation, const split::SplitProgram& program) {
  Bundle bundle;
  format::BundleManifest m;
  m.compiler = std::string("canopy ") + CANOPY_VERSION;
  std::filesystem::path root_dir =
      std::filesystem::path(compilation.sources().file(compilation.root().file).path())
          .parent_path();
  if (root_dir.empty()) root_dir = ".";
  for (const ast::Module* mod : compilation.modules()) {
    const SourceFile& f = compilation.sources().file(mod->file);
    m.sources.push_back({manifestPath(f, root_dir), format::sha256Hex(f.text())});
    // A copy for the tools that point at a node's line; the manifest's SHA-256 covers it.
    bundle.files[format::bundleSourceFile(m.sources.size() - 1, m.sources.back().path)] = f.text();
  }
  const Program& checked = *compilation.program();
  std::map<std::string, std::pair<std::string, std::string>> type_trees;  // type -> file, hash
  for (const split::HostTree& t : program.trees) {
    const split::Host& h = program.hosts.at(t.host);
    std::string file, hash;
    if (t.root) {
      try {
        const auto source_name = [&](FileId f) {
          return manifestPath(compilation.sources().file(f), root_dir);
        };
        const std::string text =
            format::writeTree(TreeLowering(program, t.host, source_name).run());
        file =
            (h.kind == split::HostKind::EachRobot ? "types/" + h.robot_type : "hosts/" + h.name) +
            ".tree";
        hash = format::sha256Hex(text);
        bundle.files[file] = text;
      } catch (const LoweringError& e) {
        bundle.problems.push_back(e);
      }
    }
    if (h.kind == split::HostKind::EachRobot) {
      type_trees[h.robot_type] = {file, hash};
      continue;
    }
    m.hosts.push_back({h.name, h.kind == split::HostKind::Planner ? "planner" : "robot",
                       h.robot_type, tickOf(h.tick_nanoseconds), file, hash});
  }
  for (const auto& [name, info] : checked.robot_types) {
    format::BundleRobotType t;
    t.name = name;
    t.tick_period = tickOf(info.settings.tick_nanoseconds);
    if (info.recovery) t.recovery = info.recovery->name;
    t.open = info.open;
    if (auto it = type_trees.find(name); it != type_trees.end()) {
      t.tree = it->second.first;
      t.tree_sha256 = it->second.second;
    }
    m.robot_types.push_back(std::move(t));
  }
  for (const split::Channel& c : program.channels) {
    format::BundleChannel ch;
    ch.index = c.index;
    ch.name = c.channel_name;
    ch.client = program.hosts.at(c.client).name;
    ch.server = program.hosts.at(c.server).name;
    ch.command_topic = c.command_topic;
    ch.state_topic = c.state_topic;
    ch.status_topic = c.status_topic;
    try {
      for (const split::Field& f : c.command) ch.command.push_back(field(f, c.range));
      for (const split::Field& f : c.state) ch.state.push_back(field(f, c.range));
    } catch (const LoweringError& e) {
      bundle.problems.push_back(e);
    }
    m.channels.push_back(std::move(ch));
  }
  if (!bundle.problems.empty()) {
    bundle.files.clear();
    return bundle;
  }
  bundle.files["manifest.json"] = format::writeManifest(m);
  return bundle;
}

std::string writeBundle(const Bundle& bundle, const std::string& dir) {
  namespace fs = std::filesystem;
  for (const auto& [path, text] : bundle.files) {
    const fs::path target = fs::path(dir) / path;
    std::error_code error;
    fs::create_directories(target.parent_path(), error);
    if (error)
      return fmt::format("cannot create directory `{}`: {}", target.parent_path().string(),
                         error.message());
    std::ofstream out(target, std::ios::binary);
    if (!(out << text)) return fmt::format("cannot write `{}`", target.string());
  }
  return {};
}

std::string describeProblems(const Bundle& bundle, const SourceManager& sources) {
  std::string out;
  for (const LoweringError& e : bundle.problems) {
    if (e.range.valid()) {
      out += fmt::format("{}:{}:{}: ", sources.file(e.range.file).path(), e.range.begin.line,
                         e.range.begin.column);
    }
    out += fmt::format("error: {}\n", e.what());
  }
  return out;
}

}  // namespace canopy::lower

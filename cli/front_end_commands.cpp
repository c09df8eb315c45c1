// `canopy check`, `canopy compile` and `canopy graph`: run the compiler's
// stages and print diagnostics or the requested stage's output.

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "canopy/compiler/compilation.h"
#include "canopy/compiler/emit/btcpp_xml.h"
#include "canopy/compiler/emit/split_printer.h"
#include "canopy/compiler/lower/bundle_writer.h"
#include "canopy/compiler/split/split_pipeline.h"
#include "canopy/compiler/syntax/ast_printer.h"
#include "canopy/security/secure_bundle.h"
#include "commands.h"

namespace canopy::cli {

void addFrontEndOptions(CLI::App& app, FrontEndOptions& options) {
  app.add_option("--diagnostics", options.diagnostics, "How to print diagnostics")
      ->check(CLI::IsMember({"text", "json"}))
      ->capture_default_str();
  app.add_option("--color", options.color, "Colour diagnostics")
      ->check(CLI::IsMember({"auto", "always", "never"}))
      ->capture_default_str();
  // One file per `--nodes` (repeat the option for more): a vector option would otherwise
  // take every following word, the program's path included.
  app.add_option("--nodes", options.node_manifests,
                 "A node manifest (JSON) of user C++ nodes to check calls against; repeat for more")
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->check(CLI::ExistingFile);
}

namespace {

void printDiagnostics(Compilation& c, const FrontEndOptions& options) {
  if (options.diagnostics == "json") {
    c.diags().printJson(std::cout);
    return;
  }
  DiagnosticEngine::RenderOptions render;
  render.color = options.color == "always" || (options.color == "auto" && ::isatty(2));
  c.diags().printText(std::cerr, render);
}

/// How far runFrontEnd goes.
enum class LastStage { Parse, Check, Split };

/// Runs the stages up to `last`, printing diagnostics. Returns the exit
/// status so far: 0, 1 or 2.
int runFrontEnd(Compilation& c, const std::string& file, const FrontEndOptions& options,
                LastStage last) {
  bool read =
      file == "-"
          ? (c.parseText("<stdin>", std::string(std::istreambuf_iterator<char>(std::cin), {})),
             true)
          : c.parseFile(file);
  if (!read || !c.ioError().empty()) {
    std::cerr << "canopy: error: " << c.ioError() << '\n';
    return 2;
  }
  if (last == LastStage::Check) c.check();
  if (last == LastStage::Split) c.split();
  printDiagnostics(c, options);
  return c.diags().hasErrors() ? 1 : 0;
}

/// Opens `path` for writing, or standard output when it is empty.
std::ostream* openOutput(const std::string& path, std::ofstream& file) {
  if (path.empty()) return &std::cout;
  file.open(path);
  if (!file) {
    std::cerr << "canopy: error: cannot write `" << path << "`\n";
    return nullptr;
  }
  return &file;
}

/// `--emit=btcpp-xml`: with `-o DIR` one `DIR/<host>.xml` per host. Standard output takes one
/// well-formed document, so only a program that runs on one host prints there; BT.CPP runs one
/// host's tree per process, and a document merging several hosts would be none of them.
int writeBtcppXml(const split::SplitProgram& program, const std::string& dir) {
  std::vector<btcpp::HostDocument> docs = btcpp::exportBtcppXml(program);
  if (dir.empty()) {
    if (docs.size() <= 1) {
      for (const btcpp::HostDocument& d : docs) std::cout << d.xml;
      return 0;
    }
    std::string hosts;
    for (const btcpp::HostDocument& d : docs) hosts += (hosts.empty() ? "" : ", ") + d.host;
    std::cerr << "canopy: error: the program runs on " << docs.size() << " hosts (" << hosts
              << "), and BehaviorTree.CPP XML is one document per host: give a directory with "
                 "-o DIR to write DIR/<host>.xml for each\n";
    return 2;
  }
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) {
    std::cerr << "canopy: error: cannot create directory `" << dir << "`: " << error.message()
              << '\n';
    return 2;
  }
  for (const btcpp::HostDocument& d : docs) {
    std::string path = (std::filesystem::path(dir) / (d.host + ".xml")).string();
    std::ofstream file(path);
    if (!(file << d.xml)) {
      std::cerr << "canopy: error: cannot write `" << path << "`\n";
      return 2;
    }
  }
  return 0;
}

/// `--secure KEYS`: the security policy of `bundle`'s manifest with the certificates in KEYS
/// (docs/security.md). Prints each problem as `FILE: error: security: ...`; returns the exit
/// status (0, 1 problems, 2 I/O) and the policy in `out`.
int securityPolicy(const lower::Bundle& bundle, const std::string& file, const std::string& keys,
                   security::SecurityPolicy& out) {
  try {
    out = security::policyFor(keys, bundle.files.at("manifest.json"));
  } catch (const std::exception& e) {
    std::cerr << "canopy: error: " << e.what() << '\n';
    return 2;
  }
  for (const auto& p : out.problems) {
    std::cerr << file << ": error: security: " << p.message << '\n';
  }
  return out.problems.empty() ? 0 : 1;
}

/// `canopy check --secure KEYS`: the checks a secured bundle of the program must pass.
int checkSecurity(Compilation& c, const std::string& file, const std::string& keys) {
  const split::SplitProgram* program = c.split();
  if (!program) return 0;
  lower::Bundle bundle = lower::buildBundle(c, *program);
  if (!bundle.problems.empty()) {
    std::cerr << lower::describeProblems(bundle, c.sources());
    return 1;
  }
  security::SecurityPolicy policy;
  return securityPolicy(bundle, file, keys, policy);
}

/// `--emit=bundle` / `-o DIR`: the bundle of docs/bundle-format.md under DIR; with `--secure
/// KEYS` also its signed security folder.
int writeBundleDir(Compilation& c, const split::SplitProgram& program, const std::string& dir,
                   const std::string& file = {}, const std::string& keys = {}) {
  if (dir.empty()) {
    std::cerr << "canopy: error: a bundle is a directory: give it with -o DIR\n";
    return 2;
  }
  lower::Bundle bundle = lower::buildBundle(c, program);
  if (!bundle.problems.empty()) {
    std::cerr << lower::describeProblems(bundle, c.sources());
    return 1;
  }
  security::SecurityPolicy policy;
  if (!keys.empty()) {
    if (const int status = securityPolicy(bundle, file, keys, policy); status != 0) return status;
  }
  std::string error = lower::writeBundle(bundle, dir);
  if (!error.empty()) {
    std::cerr << "canopy: error: " << error << '\n';
    return 2;
  }
  if (!keys.empty()) {
    try {
      security::writeSecurityFolder(keys, policy, dir);
    } catch (const std::exception& e) {
      std::cerr << "canopy: error: " << e.what() << '\n';
      return 2;
    }
  }
  return 0;
}

/// The full path of `program` on PATH, or empty.
std::string findOnPath(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    std::string candidate = (dir.empty() ? "." : dir) + "/" + program;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return {};
}

/// Pipes `dot` text through `dot -Tsvg -o output`. Returns the exit status.
int runGraphviz(const std::string& dot_exe, const std::string& dot_text,
                const std::string& output) {
  int fds[2];
  if (::pipe(fds) != 0) {
    std::cerr << "canopy: error: cannot start `dot`\n";
    return 2;
  }
  pid_t pid = ::fork();
  if (pid < 0) {
    std::cerr << "canopy: error: cannot start `dot`\n";
    return 2;
  }
  if (pid == 0) {
    ::dup2(fds[0], 0);
    ::close(fds[0]);
    ::close(fds[1]);
    std::string out = "-o" + output;
    char* argv[] = {const_cast<char*>("dot"), const_cast<char*>("-Tsvg"), out.data(), nullptr};
    ::execv(dot_exe.c_str(), argv);
    ::_exit(127);
  }
  ::close(fds[0]);
  std::size_t done = 0;
  while (done < dot_text.size()) {
    ssize_t n = ::write(fds[1], dot_text.data() + done, dot_text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    done += static_cast<std::size_t>(n);
  }
  ::close(fds[1]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::cerr << "canopy: error: `dot -Tsvg` failed writing `" << output << "`\n";
    return 2;
  }
  return 0;
}

}  // namespace

Command addCheck(CLI::App& app) {
  auto* cmd = app.add_subcommand("check", "Check a .task program and report every error in it");
  cmd->footer(
      "Exit status: 0 no errors, 1 the program has errors, 2 usage or I/O error.\n"
      "Example:\n  canopy check examples/patrol/patrol.task");
  auto file = std::make_shared<std::string>();
  auto options = std::make_shared<FrontEndOptions>();
  cmd->add_option("file", *file, "The .task program ('-' reads standard input)")->required();
  addFrontEndOptions(*cmd, *options);
  auto secure = std::make_shared<std::string>();
  cmd->add_option("--secure", *secure,
                  "A keys directory (canopy keys): also check the program's DDS permissions");
  return [file, options, secure] {
    CompileOptions co;
    co.node_manifests = options->node_manifests;
    Compilation c(co);
    if (secure->empty()) return runFrontEnd(c, *file, *options, LastStage::Check);
    const int status = runFrontEnd(c, *file, *options, LastStage::Split);
    return status != 0 ? status : checkSecurity(c, *file, *secure);
  };
}

Command addCompile(CLI::App& app) {
  auto* cmd = app.add_subcommand("compile", "Compile a .task program");
  cmd->footer(
      "Stages for --emit:\n"
      "  ast     the syntax tree with source positions (after parsing)\n"
      "  check   nothing but diagnostics (after semantic and split checks)\n"
      "  split   one behavior tree per host, in the paper's notation, and the\n"
      "          channels (DDS topics) between them; see docs/split.md\n"
      "  dot     the split program as Graphviz, one cluster per host\n"
      "  btcpp-xml  BehaviorTree.CPP v4 XML, one document per host: -o DIR writes\n"
      "          DIR/<host>.xml; without -o, a one-host program's document\n"
      "          goes to standard output\n"
      "  bundle  the deployable bundle in -o DIR (the default with -o and no --emit);\n"
      "          see docs/bundle-format.md\n"
      "--secure KEYS (with -o) also writes BUNDLE/security: the governance and one\n"
      "          permissions document per host, signed by KEYS's CA; docs/security.md\n"
      "Example:\n  canopy compile --emit=split examples/patrol/patrol.task");
  auto file = std::make_shared<std::string>();
  auto emit = std::make_shared<std::string>("check");
  auto out = std::make_shared<std::string>();
  auto options = std::make_shared<FrontEndOptions>();
  cmd->add_option("file", *file, "The .task program ('-' reads standard input)")->required();
  auto* emit_option = cmd->add_option("--emit", *emit, "What to print");
  emit_option->check(CLI::IsMember({"ast", "check", "split", "dot", "btcpp-xml", "bundle"}))
      ->capture_default_str();
  cmd->add_option("-o,--output", *out, "Write the output here instead of standard output");
  addFrontEndOptions(*cmd, *options);
  auto secure = std::make_shared<std::string>();
  cmd->add_option("--secure", *secure,
                  "A keys directory (canopy keys): the bundle gets signed DDS Security documents");
  return [file, emit, emit_option, out, options, secure] {
    CompileOptions co;
    co.node_manifests = options->node_manifests;
    Compilation c(co);
    // `-o DIR` without `--emit` writes the bundle.
    if (emit_option->count() == 0 && !out->empty()) *emit = "bundle";
    if (!secure->empty() && *emit != "bundle") {
      std::cerr << "canopy: error: --secure signs a bundle: give it with -o DIR\n";
      return 2;
    }
    bool wants_split =
        *emit == "split" || *emit == "dot" || *emit == "btcpp-xml" || *emit == "bundle";
    LastStage last = *emit == "ast" ? LastStage::Parse
                     : wants_split  ? LastStage::Split
                                    : LastStage::Check;
    int status = runFrontEnd(c, *file, *options, last);
    const split::SplitProgram* program = wants_split ? c.split() : nullptr;
    if (status != 0) return status;
    if (*emit == "btcpp-xml") return program ? writeBtcppXml(*program, *out) : 0;
    if (*emit == "bundle") return program ? writeBundleDir(c, *program, *out, *file, *secure) : 0;
    std::ofstream file_out;
    std::ostream* o = openOutput(*out, file_out);
    if (!o) return 2;
    if (*emit == "ast") printAst(*o, c.root(), c.sources());
    if (*emit == "split" && program) split::printSplit(*o, *program, c.sources());
    if (*emit == "dot" && program) split::printDot(*o, *program);
    return 0;
  };
}

Command addGraph(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("graph", "Draw the split program as an SVG picture (needs Graphviz)");
  cmd->footer(
      "Runs `dot -Tsvg` on the split program: one box per host, dashed arrows from each\n"
      "action client to its server, labelled with the topic. Robots of a type that run the\n"
      "same tree are drawn once, labelled with their names (\"r1, r2, r3 — Turtle\"), with\n"
      "one labelled arrow per channel; --per-robot draws every robot's tree, as\n"
      "`canopy compile --emit=dot` does.\n"
      "Exit status: 0 written, 1 the program has errors, 2 usage or I/O error or no Graphviz.\n"
      "Example:\n  canopy graph examples/patrol/patrol.task -o patrol.svg");
  auto file = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto options = std::make_shared<FrontEndOptions>();
  cmd->add_option("file", *file, "The .task program ('-' reads standard input)")->required();
  cmd->add_option("-o,--output", *out, "The SVG file to write")->required();
  auto per_robot = std::make_shared<bool>(false);
  cmd->add_flag("--per-robot", *per_robot, "Draw every robot's tree, not one per robot type");
  addFrontEndOptions(*cmd, *options);
  return [file, out, options, per_robot] {
    std::string dot_exe = findOnPath("dot");
    if (dot_exe.empty()) {
      std::cerr << "canopy: error: `canopy graph` needs Graphviz's `dot`, which is not on PATH; "
                   "install it with: sudo apt-get install graphviz\n";
      return 2;
    }
    CompileOptions co;
    co.node_manifests = options->node_manifests;
    Compilation c(co);
    int status = runFrontEnd(c, *file, *options, LastStage::Split);
    const split::SplitProgram* program = c.split();
    if (status != 0 || !program) return status;
    std::ostringstream dot;
    split::printDot(dot, *program,
                    *per_robot ? split::DotLayout::PerHost : split::DotLayout::ByType);
    return runGraphviz(dot_exe, dot.str(), *out);
  };
}

}  // namespace canopy::cli

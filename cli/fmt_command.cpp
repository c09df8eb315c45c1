// `canopy fmt`: rewrite .task files in the canonical layout, or with
// --check only report which ones are not in it.

#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <iostream>
#include <iterator>

#include "canopy/compiler/syntax/formatter.h"
#include "canopy/compiler/syntax/parse.h"
#include "commands.h"

namespace canopy::cli {
namespace {

struct FmtOptions {
  std::vector<std::string> files;
  bool check = false;
  std::string color = "auto";
};

/// The formatted text of `text`, or an exit status: 1 when it has syntax
/// errors (printed), 2 when formatting would lose a comment or break the file.
struct FormatOutcome {
  std::string text;
  int status = 0;
};

FormatOutcome formatOne(const std::string& path, std::string text, const FmtOptions& options) {
  SourceManager sources;
  DiagnosticEngine diags(sources);
  FileId id = sources.add(path, std::move(text));
  std::unique_ptr<ast::Module> module = parseModule(sources.file(id), diags);
  if (diags.hasErrors()) {
    DiagnosticEngine::RenderOptions render;
    render.color = options.color == "always" || (options.color == "auto" && ::isatty(2));
    diags.printText(std::cerr, render);
    return {{}, 1};
  }
  FormatOutcome out{formatModule(*module), 0};

  // The formatter's contract, checked on every run: the result parses and
  // keeps every comment. A file is never rewritten into something worse.
  FileId again = sources.add(path, out.text);
  DiagnosticEngine again_diags(sources);
  std::unique_ptr<ast::Module> reparsed = parseModule(sources.file(again), again_diags);
  if (again_diags.hasErrors() || commentTexts(*reparsed) != commentTexts(*module)) {
    std::cerr << "canopy: internal error: formatting `" << path
              << "` would change its meaning or comments; the file is left as it is\n";
    return {{}, 2};
  }
  return out;
}

int formatStdin(const FmtOptions& options) {
  std::string text(std::istreambuf_iterator<char>(std::cin), {});
  if (!std::cin.eof() && std::cin.fail()) {
    std::cerr << "canopy: error: cannot read standard input\n";
    return 2;
  }
  FormatOutcome out = formatOne("<stdin>", text, options);
  if (out.status != 0) return out.status;
  if (options.check) {
    if (out.text == text) return 0;
    std::cout << "<stdin>\n";
    return 1;
  }
  std::cout << out.text;
  return std::cout ? 0 : 2;
}

int formatFile(const std::string& path, const FmtOptions& options) {
  std::string text, error;
  if (!readFile(path, text, error)) {
    std::cerr << "canopy: error: " << error << '\n';
    return 2;
  }
  FormatOutcome out = formatOne(path, text, options);
  if (out.status != 0 || out.text == text) return out.status;
  if (options.check) {
    std::cout << path << '\n';
    return 1;
  }
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  file << out.text;
  file.close();
  if (!file) {
    std::cerr << "canopy: error: cannot write `" << path << "`\n";
    return 2;
  }
  return 0;
}

}  // namespace

Command addFmt(CLI::App& app) {
  auto* cmd = app.add_subcommand("fmt", "Rewrite .task files in canopy's one canonical layout");
  cmd->footer(
      "The layout: 2-space indent, one statement per line, `{` on the line it opens,\n"
      "single spaces around operators, `=` and `->`, only the parentheses the\n"
      "meaning needs, arrays longer than 100 columns one element per line. Every\n"
      "comment is kept; at most one blank line between statements is kept.\n"
      "A file with syntax errors is never rewritten: its errors are printed.\n"
      "\n"
      "Exit status: 0 done (with --check: every file already formatted), 1 a file\n"
      "has syntax errors (or, with --check, would change), 2 usage or I/O error.\n"
      "Examples:\n"
      "  canopy fmt examples/patrol/patrol.task     rewrite in place\n"
      "  canopy fmt --check $(git ls-files '*.task')  list files that need it\n"
      "  canopy fmt - < in.task > out.task          format a stream");
  auto options = std::make_shared<FmtOptions>();
  cmd->add_option("files", options->files, "The .task files to format ('-' for standard input)")
      ->required();
  cmd->add_flag("--check", options->check,
                "Change nothing; print the files that would change and exit 1 if any would");
  cmd->add_option("--color", options->color, "Colour diagnostics")
      ->check(CLI::IsMember({"auto", "always", "never"}))
      ->capture_default_str();
  return [options] {
    int status = 0;
    for (const std::string& path : options->files) {
      int s = path == "-" ? formatStdin(*options) : formatFile(path, *options);
      status = std::max(status, s);
    }
    return status;
  };
}

}  // namespace canopy::cli

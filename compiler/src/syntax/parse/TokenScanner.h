#pragma once
// A hand-written scanner for the tokens of grammar/CanopyLexer.g4, inside the
// parse wall. ANTLR 4.9's generated lexer runs at about 1.3 MB/s here and was
// most of the front end's time; this one produces the same tokens (type,
// channel, text, line, column, code-point indices) at memory speed. The
// grammar stays the definition: keywords and punctuation are read from the
// generated lexer's vocabulary, and tests/compiler/parse checks that both lexers give
// identical token streams on every .task file and on random input.

#include <antlr4-runtime.h>

#include <functional>
#include <memory>
#include <string_view>
#include <vector>

namespace canopy::parse {

/// Called with each token as it is made; returning false stops the scan.
using TokenFilter = std::function<bool(const antlr4::Token&)>;

/// Scans `text` (valid UTF-8) into tokens, ending with EOF (also when
/// `filter` stopped the scan early). The tokens point into `text`, which
/// must outlive them.
std::vector<std::unique_ptr<antlr4::Token>> scanTokens(std::string_view text,
                                                       const TokenFilter& filter = {});

}  // namespace canopy::parse

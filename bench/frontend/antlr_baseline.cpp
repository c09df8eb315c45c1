#include "antlr_baseline.h"

#include <antlr4-runtime.h>

#include "CanopyLexer.h"
#include "CanopyParser.h"

namespace canopy::bench {

std::size_t antlrLexAndParse(const std::string& text) {
  antlr4::ANTLRInputStream input(text);
  grammar::CanopyLexer lexer(&input);
  lexer.removeErrorListeners();
  antlr4::CommonTokenStream tokens(&lexer);
  grammar::CanopyParser parser(&tokens);
  parser.removeErrorListeners();
  parser.program();
  return parser.getNumberOfSyntaxErrors();
}

}  // namespace canopy::bench

# Generates the ANTLR lexer and parser at build time (never committed) and
# builds them as canopy_grammar. Only compiler/src/syntax/parse/ links this library, so
# ANTLR headers stay behind one wall.
find_package(antlr4-runtime 4.9 REQUIRED CONFIG)
find_package(Java 11 REQUIRED COMPONENTS Runtime)
find_program(ANTLR4_TOOL antlr4 REQUIRED)

set(gen ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(antlr_flags -Dlanguage=Cpp -visitor -no-listener -package canopy::grammar -Xexact-output-dir)
set(lexer_out ${gen}/CanopyLexer.cpp ${gen}/CanopyLexer.h ${gen}/CanopyLexer.tokens)
set(parser_out ${gen}/CanopyParser.cpp ${gen}/CanopyParser.h
               ${gen}/CanopyParserVisitor.cpp ${gen}/CanopyParserVisitor.h
               ${gen}/CanopyParserBaseVisitor.cpp ${gen}/CanopyParserBaseVisitor.h)

add_custom_command(
  OUTPUT ${lexer_out}
  COMMAND ${ANTLR4_TOOL} ${antlr_flags} -o ${gen} ${CMAKE_CURRENT_SOURCE_DIR}/CanopyLexer.g4
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/CanopyLexer.g4
  COMMENT "ANTLR: generating the .task lexer"
  VERBATIM)
add_custom_command(
  OUTPUT ${parser_out}
  COMMAND ${ANTLR4_TOOL} ${antlr_flags} -lib ${gen} -o ${gen} ${CMAKE_CURRENT_SOURCE_DIR}/CanopyParser.g4
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/CanopyParser.g4 ${gen}/CanopyLexer.tokens
  COMMENT "ANTLR: generating the .task parser"
  VERBATIM)

add_library(canopy_grammar STATIC
  ${gen}/CanopyLexer.cpp ${gen}/CanopyParser.cpp
  ${gen}/CanopyParserVisitor.cpp ${gen}/CanopyParserBaseVisitor.cpp)
# The generated lexer uses u8 literals that do not compile as C++20.
set_target_properties(canopy_grammar PROPERTIES CXX_STANDARD 17 POSITION_INDEPENDENT_CODE ON)
target_compile_options(canopy_grammar PRIVATE -w)
target_include_directories(canopy_grammar SYSTEM PUBLIC ${gen} ${ANTLR4_INCLUDE_DIR})
target_link_libraries(canopy_grammar PUBLIC antlr4_shared)
add_library(canopy::grammar ALIAS canopy_grammar)

# canopy::ast — sources, diagnostics, types and the AST: what every stage shares.
add_library(canopy_ast STATIC
  src/source.cpp
  src/diagnostics.cpp
  src/types.cpp
  src/ast.cpp
)
target_include_directories(canopy_ast PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(canopy_ast PUBLIC fmt::fmt PRIVATE canopy::warnings nlohmann_json::nlohmann_json)
add_library(canopy::ast ALIAS canopy_ast)

# canopy::parse — the ANTLR wall: the only library that sees generated code.
add_library(canopy_parse STATIC parse/AstBuilder.cpp parse/TokenScanner.cpp)
target_link_libraries(canopy_parse PUBLIC canopy::ast PRIVATE canopy::grammar canopy::warnings)
add_library(canopy::parse ALIAS canopy_parse)

# canopy::compiler — from source text to a checked program (later: split
# bundles). Must not depend on DDS or OMPL.
add_library(canopy_compiler STATIC
  src/ast_printer.cpp
  src/compilation.cpp
  src/formatter.cpp
  src/sema.cpp
  src/split/split_ir.cpp
  src/split/blackboard_access.cpp
  src/split/instantiate.cpp
  src/split/host_assignment.cpp
  src/split/split_checks.cpp
  src/split/split_pass.cpp
  src/split/split_pipeline.cpp
  src/split/split_printer.cpp
  src/export/btcpp_xml.cpp
)
target_link_libraries(canopy_compiler
  PUBLIC canopy::ast canopy::parse
  PRIVATE canopy::warnings canopy::stdlib_modules nlohmann_json::nlohmann_json)
add_library(canopy::compiler ALIAS canopy_compiler)
add_subdirectory(backend)

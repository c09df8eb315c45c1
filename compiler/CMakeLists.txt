# The compiler, one folder per stage in the order a program flows through them
# (docs/architecture.md): syntax (sources, diagnostics, the AST, the ANTLR wall, the formatter)
# -> sema -> split -> emit (the paper's notation, dot, BehaviorTree.CPP XML) and lower (bundles
# of canopy::format trees). Headers sit under include/canopy/compiler/<stage>/. Nothing here
# depends on the engine, DDS or OMPL.

# canopy::syntax — sources, diagnostics, types and the AST: what every stage shares; the
# formatter and the AST printer read only the AST.
add_library(canopy_syntax STATIC
  src/syntax/source.cpp
  src/syntax/diagnostics.cpp
  src/syntax/types.cpp
  src/syntax/ast.cpp
  src/syntax/ast_printer.cpp
  src/syntax/formatter.cpp
)
target_include_directories(canopy_syntax PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(canopy_syntax PUBLIC fmt::fmt canopy::format PRIVATE canopy::warnings nlohmann_json::nlohmann_json)
add_library(canopy::syntax ALIAS canopy_syntax)

# canopy::parse — the ANTLR wall: the only library that sees generated code.
add_library(canopy_parse STATIC src/syntax/parse/AstBuilder.cpp src/syntax/parse/TokenScanner.cpp)
# The format gives it the one duration syntax (canopy/format/duration.h).
target_link_libraries(canopy_parse PUBLIC canopy::syntax
  PRIVATE canopy::grammar canopy::format canopy::warnings)
add_library(canopy::parse ALIAS canopy_parse)

# canopy::compiler — from source text to a checked, split program and its exports.
add_library(canopy_compiler STATIC
  src/compilation.cpp
  src/sema/sema.cpp
  src/sema/constant_folding.cpp
  src/split/split_ir.cpp
  src/split/blackboard_access.cpp
  src/split/instantiate.cpp
  src/split/host_assignment.cpp
  src/split/split_checks.cpp
  src/split/split_pass.cpp
  src/split/split_pipeline.cpp
  src/emit/split_printer.cpp
  src/emit/btcpp_xml.cpp
)
# The format gives the split its channel names (canopy/format/channel_names.h).
target_link_libraries(canopy_compiler
  PUBLIC canopy::syntax canopy::parse
  PRIVATE canopy::format canopy::warnings canopy::stdlib_modules nlohmann_json::nlohmann_json)
add_library(canopy::compiler ALIAS canopy_compiler)

# canopy::lower — a split program -> canopy::format TreeSpecs -> a bundle directory. Stands on
# the format, beside the engine, never on it.
add_library(canopy_lower STATIC
  src/lower/expression_lowering.cpp
  src/lower/tree_lowering.cpp
  src/lower/bundle_writer.cpp
)
add_library(canopy::lower ALIAS canopy_lower)
target_link_libraries(canopy_lower PUBLIC canopy::compiler canopy::format
  PRIVATE canopy::warnings canopy::stdlib_modules)
target_compile_definitions(canopy_lower PRIVATE CANOPY_VERSION="${PROJECT_VERSION}")

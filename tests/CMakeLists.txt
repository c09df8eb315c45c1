# The tests mirror the parts (docs/architecture.md): compiler/<stage>, engine (with its
# conformance suite), transport, agent, sim; then the tests that cross parts: bundle (compile,
# load, tick), differential (split against unsplit), fuzz, examples, and style.
find_package(GTest REQUIRED)
include(GoogleTest)
foreach(dir
    format compiler/unit compiler/parse compiler/golden compiler/diagnostics compiler/formatter
    compiler/hostile compiler/split compiler/emit
    engine engine/conformance transport agent sim/unit sim/runner
    bundle differential fuzz examples style sim/e2e install security monitor)
  add_subdirectory(${dir})
endforeach()

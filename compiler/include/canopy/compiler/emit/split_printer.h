#pragma once
/// `--emit=split` and `--emit=dot`: the split program for people.
///
/// printSplit writes the paper's notation, one tree per host under
/// `AsyncParallel`, then every channel with its three topics and the fields
/// of its command and state. printDot writes Graphviz: one cluster per host,
/// client-to-server edges dashed and labelled with the topic. Both are
/// deterministic: they depend only on the program, in declaration order.

#include <iosfwd>

#include "canopy/compiler/split/split_ir.h"
#include "canopy/compiler/syntax/source.h"

namespace canopy::split {

void printSplit(std::ostream& out, const SplitProgram& program, const SourceManager& sources);
/// How printDot draws the robots: PerHost, one cluster per host; ByType, the robots of a type
/// whose trees are the same (but for their own channels) drawn once, labelled with their names
/// ("r1, r2, r3 — Turtle"), with one labelled edge per channel of the type. `canopy graph`
/// draws ByType unless asked (`--per-robot`); the picture then reads at 800 px for the patrol.
enum class DotLayout { PerHost, ByType };
void printDot(std::ostream& out, const SplitProgram& program,
              DotLayout layout = DotLayout::PerHost);

/// `100ms`, `2s`, `default` for 0.
std::string tickText(std::int64_t nanoseconds);
/// One line describing a node: `Sequence`, `Action Spin(angle = 3.14)`,
/// `ActionClient a1 -> /r1/navigate`.
std::string nodeLabel(const Node& n, const SplitProgram& program);

}  // namespace canopy::split

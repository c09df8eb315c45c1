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
void printDot(std::ostream& out, const SplitProgram& program);

/// `100ms`, `2s`, `default` for 0.
std::string tickText(std::int64_t nanoseconds);
/// One line describing a node: `Sequence`, `Action Spin(angle = 3.14)`,
/// `ActionClient a1 -> /r1/navigate`.
std::string nodeLabel(const Node& n, const SplitProgram& program);

}  // namespace canopy::split

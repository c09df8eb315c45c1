#pragma once

/// The text form of a TreeSpec: what `canopy build --emit=tree` prints, what the conformance
/// cases are written in, and a stable, diffable serialisation. write() is deterministic and
/// read(write(spec)) == spec; write(read(text)) == text for any text write() produced.
///
///   canopy-tree 2                              format version, always the first line
///   host robot1
///   period 100ms                               tick period
///   source 1 "patrol.task"                     a source file that at= refers to, from 1
///   slot battery float = 0.5                   typed slot, optional initial value
///   slot goals pose[] = [(1.0, 2.0, 0.0), (3.0, 4.0, 1.5)]
///   slot path opaque Path                      opaque slot of a user type
///   param robot string = "r1"                  a slot that TreeOptions::parameters may set
///   channel /robot1/nav client command=[goal] state=[pos]
///   tree
///   Sequence root doc="Patrol the four goals." at=1:12:3
///     Condition low {load battery; push.f 0.2; lt.f} source="battery < 0.2"
///     Parallel both success=-1 failure=1
///       UserNode move type=MoveTo .goal=$goal .speed=0.5
///       ActionClient go channel=/robot1/nav
///
/// After `tree`, one line per node in pre-order, indented two spaces per depth: the kind, the
/// name, then kind parameters (key=value, every one of kindInfo(kind).params, in that order),
/// type= and channel= references, ports (.port=$slot or .port=literal), the expression in
/// braces (assembly, see expression.h) with its source=, doc=, and at=FILE:LINE:COLUMN, where
/// the node comes from in source FILE (TreeSpec::origins; absent: no position). Literals: true
/// 42 0.5 "text" 100ms (x, y, yaw) [a, b] [:int]. Lines that are blank or start with '#' are
/// ignored. Version 1 files (`canopy-tree 1`, no sources and no at=) are read too.

#include <stdexcept>
#include <string>
#include <string_view>

#include "canopy/format/tree_spec.h"

namespace canopy::format {

/// A problem in a tree file; what() is "line N: problem".
class TreeFormatError : public SpecError {
 public:
  TreeFormatError(int line, const std::string& problem);
  int line() const { return line_; }

 private:
  int line_;
};

std::string writeTree(const TreeSpec& spec);

/// Parses and validates (validateTree); throws TreeFormatError.
TreeSpec readTree(std::string_view text);

}  // namespace canopy::format

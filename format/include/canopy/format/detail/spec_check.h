#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include "canopy/format/tree_spec.h"

namespace canopy::format::detail {

/// Every check of validateTree except expression bytecode; sibling-name uniqueness only when
/// asked (it hashes every name, the only part that is not a plain linear scan).
void checkStructure(const TreeSpec& spec, bool check_sibling_names);

/// A word of the tree format (a node, slot or channel name, a type): printable, no blanks or
/// control characters, which a written tree could not give back unchanged.
bool plainWord(std::string_view w);

/// A Parallel/ParallelAll threshold with negative values counted from the number of children.
std::int64_t resolveThreshold(std::int64_t threshold, std::int64_t children);

/// Number of children of node i.
std::int64_t childCount(const TreeSpec& spec, std::uint32_t i);

/// The one way to mint a SpecSeal: validates `spec` as validateTree does (throws SpecError) and,
/// in the same pass, records each expression's maximum stack depth and the fingerprint.
struct SealAccess {
  static void validateAndSeal(TreeSpec& spec);
  static std::uint64_t fingerprint(const TreeSpec& spec);
};

}  // namespace canopy::format::detail

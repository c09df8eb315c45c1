#pragma once

#include <any>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "canopy/engine/vocabulary.h"

namespace canopy::engine {

/// The typed storage of one host tree. Every slot lives at a fixed offset of one contiguous
/// arena for the blackboard's whole life, so ports and compiled expressions hold raw addresses
/// resolved at load: reading or writing a slot while ticking is one memory access, with no
/// lookup, lock or allocation (strings, arrays and opaque values may allocate when they grow).
///
/// C++ representation per type: bool, std::int64_t, double, std::string, Duration, Pose2D,
/// std::vector<T> for arrays (std::vector<bool> for bool arrays), std::any for opaque values.
///
/// Not thread-safe: only the thread that ticks the tree touches it.
class Blackboard {
 public:
  explicit Blackboard(const BlackboardSpec& spec);
  ~Blackboard();
  Blackboard(const Blackboard&) = delete;
  Blackboard& operator=(const Blackboard&) = delete;

  std::size_t size() const { return slots_.size(); }
  std::string_view name(std::int32_t slot) const { return slots_[slot].name; }
  ValueType type(std::int32_t slot) const { return slots_[slot].type; }
  std::string_view opaqueType(std::int32_t slot) const { return slots_[slot].opaque_type; }
  /// Index of the named slot, or -1 (linear search: load time only).
  std::int32_t find(std::string_view name) const;

  /// Typed address of a slot; throws SpecError when T is not the slot's type. For opaque
  /// types T the address is of the std::any holding it.
  template <class T>
  auto* address(std::int32_t slot) {
    checkType(slot, TypeTraits<T>::type, TypeTraits<T>::opaque_name);
    if constexpr (TypeTraits<T>::type.base == BaseType::Opaque) {
      return reinterpret_cast<std::any*>(raw(slot));
    } else {
      return reinterpret_cast<T*>(raw(slot));
    }
  }

  /// Convenience access by name for tests and tools (does a lookup; never on the tick path).
  template <class T>
  const T& get(std::string_view name) {
    return *address<T>(require(name));
  }
  template <class T>
  void set(std::string_view name, T value) {
    *address<T>(require(name)) = std::move(value);
  }

  /// Generic, allocating access (tools, messages, tree parameters).
  Value value(std::int32_t slot) const;
  /// Throws SpecError when the value's type is not the slot's type.
  void assign(std::int32_t slot, const Value& value);

  std::byte* raw(std::int32_t slot) { return arena_.get() + slots_[slot].offset; }
  /// Start of the arena: raw(slot) == base() + offset(slot).
  std::byte* base() { return arena_.get(); }
  std::uint32_t offset(std::int32_t slot) const { return slots_[slot].offset; }
  const std::byte* raw(std::int32_t slot) const { return arena_.get() + slots_[slot].offset; }
  /// Bytes owned (arena plus the slot table), for memory accounting.
  std::size_t footprint() const;

 private:
  struct Slot {
    std::string name;
    std::string opaque_type;
    ValueType type;
    std::uint32_t offset;
  };
  void checkType(std::int32_t slot, ValueType type, std::string_view opaque_name) const;
  std::int32_t require(std::string_view name) const;

  std::vector<Slot> slots_;
  std::unique_ptr<std::byte[]> arena_;
  std::size_t arena_size_ = 0;
};

}  // namespace canopy::engine

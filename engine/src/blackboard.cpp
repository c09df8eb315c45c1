#include "canopy/engine/blackboard.h"

#include <fmt/format.h>

#include <new>

#include "canopy/format/detail/type_dispatch.h"

namespace canopy::engine {

namespace {
constexpr std::size_t kAlign = 8;
static_assert(alignof(std::any) <= kAlign && alignof(std::string) <= kAlign);
// Plain new[] aligns to this already, and arena_'s delete[] must match the new[] (an aligned
// new[] paired with a plain delete[] is undefined; the tree fuzzer's ASan found it).
static_assert(kAlign <= __STDCPP_DEFAULT_NEW_ALIGNMENT__);

std::size_t roundUp(std::size_t n) {
  return (n + kAlign - 1) / kAlign * kAlign;
}
}  // namespace

Blackboard::Blackboard(const BlackboardSpec& spec) {
  slots_.reserve(spec.slots.size());
  std::size_t offset = 0;
  for (const SlotSpec& s : spec.slots) {
    const std::size_t size =
        format::detail::visitType(s.type, []<class T>(std::type_identity<T>) { return sizeof(T); });
    slots_.push_back({s.name, s.opaque_type, s.type, static_cast<std::uint32_t>(offset)});
    offset += roundUp(size);
  }
  arena_size_ = offset;
  arena_ = std::make_unique_for_overwrite<std::byte[]>(offset == 0 ? kAlign : offset);
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    format::detail::visitType(slots_[i].type, [&]<class T>(std::type_identity<T>) {
      new (raw(static_cast<std::int32_t>(i))) T();
    });
  }
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    if (!spec.slots[i].initial.empty()) assign(static_cast<std::int32_t>(i), spec.slots[i].initial);
  }
}

Blackboard::~Blackboard() {
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    format::detail::visitType(slots_[i].type, [&]<class T>(std::type_identity<T>) {
      std::launder(reinterpret_cast<T*>(raw(static_cast<std::int32_t>(i))))->~T();
    });
  }
}

std::int32_t Blackboard::find(std::string_view name) const {
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    if (slots_[i].name == name) return static_cast<std::int32_t>(i);
  }
  return -1;
}

std::int32_t Blackboard::require(std::string_view name) const {
  const std::int32_t slot = find(name);
  if (slot < 0) throw SpecError(fmt::format("no blackboard slot named '{}'", name));
  return slot;
}

void Blackboard::checkType(std::int32_t slot, ValueType type, std::string_view opaque_name) const {
  const Slot& s = slots_[slot];
  if (s.type != type || (type.base == BaseType::Opaque && s.opaque_type != opaque_name)) {
    throw SpecError(fmt::format("slot '{}' holds {}{}, accessed as {}{}", s.name, typeName(s.type),
                                s.opaque_type.empty() ? "" : ":" + s.opaque_type, typeName(type),
                                opaque_name.empty() ? "" : ":" + std::string(opaque_name)));
  }
}

Value Blackboard::value(std::int32_t slot) const {
  return format::detail::visitType(slots_[slot].type, [&]<class T>(std::type_identity<T>) -> Value {
    if constexpr (std::is_same_v<T, std::any>) {
      return Value();
    } else {
      return Value(*std::launder(reinterpret_cast<const T*>(raw(slot))));
    }
  });
}

void Blackboard::assign(std::int32_t slot, const Value& value) {
  format::detail::visitType(slots_[slot].type, [&]<class T>(std::type_identity<T>) {
    if constexpr (std::is_same_v<T, std::any>) {
      throw SpecError(
          fmt::format("opaque slot '{}' cannot be assigned a value", slots_[slot].name));
    } else {
      T* target = std::launder(reinterpret_cast<T*>(raw(slot)));
      if (const T* v = value.get<T>()) {
        *target = *v;
        return;
      }
      if constexpr (std::is_same_v<T, double>) {
        if (const std::int64_t* i = value.get<std::int64_t>()) {
          *target = static_cast<double>(*i);
          return;
        }
      }
      const auto held = value.type();
      throw SpecError(fmt::format("slot '{}' holds {}, given a {} value", slots_[slot].name,
                                  typeName(slots_[slot].type),
                                  held ? typeName(*held) : std::string("empty")));
    }
  });
}

std::size_t Blackboard::footprint() const {
  std::size_t bytes = arena_size_ + slots_.capacity() * sizeof(Slot);
  for (const Slot& s : slots_) {
    if (s.name.size() > 15) bytes += s.name.capacity();
  }
  return bytes;
}

}  // namespace canopy::engine

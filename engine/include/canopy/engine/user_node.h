#pragma once

/// The contract of a user C++ node (action or condition):
///
///   class MoveTo : public canopy::engine::StatefulActionNode {
///    public:
///     static constexpr std::string_view kGoal = "goal";     // port names as constants
///     static constexpr std::string_view kDescription = "Drive to a pose.";   // optional
///     static canopy::engine::PortList providedPorts() {
///       return {canopy::engine::inputPort<canopy::format::Pose2D>(kGoal, "target pose")};
///     }
///     explicit MoveTo(const canopy::engine::NodeContext& ctx)
///         : goal_(ctx.input<canopy::format::Pose2D>(kGoal)) {}
///     NodeStatus onStart() override;  NodeStatus onRunning() override;  void onHalted() override;
///    private:
///     canopy::engine::InputPort<canopy::format::Pose2D> goal_;
///   };
///   CANOPY_REGISTER_NODE(MoveTo, "MoveTo", Robot)     // see registry.h
///
/// Ports are resolved once, in the constructor, to the address of a blackboard slot or of a
/// constant: get() and set() are one memory access. Everything runs on the ticking thread;
/// work that takes time runs elsewhere (a thread the node owns) and, when it finishes, calls
/// Waker::wake() so the tree is ticked at once. onStart/onRunning must never block.

#include <any>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "canopy/engine/blackboard.h"
#include "canopy/engine/clock.h"
#include "canopy/engine/host_context.h"
#include "canopy/engine/vocabulary.h"

namespace canopy::engine {

enum class PortDirection : std::uint8_t { Input, Output, InOut };

struct PortInfo {
  std::string name;
  PortDirection direction = PortDirection::Input;
  ValueType type;
  std::string opaque_type;  ///< For opaque ports: the user type's registered name.
  std::string description;
  Value default_value;  ///< Empty: the port must be bound.
};
using PortList = std::vector<PortInfo>;

template <class T>
PortInfo inputPort(std::string_view name, std::string_view description,
                   std::optional<T> default_value = std::nullopt) {
  PortInfo p{std::string(name),        PortDirection::Input,
             TypeTraits<T>::type,      std::string(TypeTraits<T>::opaque_name),
             std::string(description), {}};
  if constexpr (TypeTraits<T>::type.base != BaseType::Opaque) {
    if (default_value) p.default_value = Value(*default_value);
  }
  return p;
}
template <class T>
PortInfo outputPort(std::string_view name, std::string_view description) {
  return {std::string(name),        PortDirection::Output,
          TypeTraits<T>::type,      std::string(TypeTraits<T>::opaque_name),
          std::string(description), {}};
}
template <class T>
PortInfo inoutPort(std::string_view name, std::string_view description) {
  return {std::string(name),        PortDirection::InOut,
          TypeTraits<T>::type,      std::string(TypeTraits<T>::opaque_name),
          std::string(description), {}};
}

/// Read access to a port, resolved at load. For opaque types get() returns nullptr until a
/// value of type T has been written.
template <class T>
class InputPort {
 public:
  InputPort() = default;
  explicit InputPort(const void* address) : address_(address) {}
  decltype(auto) get() const {
    if constexpr (TypeTraits<T>::type.base == BaseType::Opaque) {
      return std::any_cast<T>(static_cast<const std::any*>(address_));
    } else {
      return static_cast<const T&>(*static_cast<const T*>(address_));
    }
  }

 private:
  const void* address_ = nullptr;
};

/// Write (and read back) access to an output or inout port. An unbound output writes to a
/// private scratch value, so node code never checks.
template <class T>
class OutputPort {
 public:
  OutputPort() = default;
  explicit OutputPort(void* address) : address_(address) {}
  void set(T value) {
    if constexpr (TypeTraits<T>::type.base == BaseType::Opaque) {
      *static_cast<std::any*>(address_) = std::move(value);
    } else {
      *static_cast<T*>(address_) = std::move(value);
    }
  }
  decltype(auto) get() const {
    if constexpr (TypeTraits<T>::type.base == BaseType::Opaque) {
      return std::any_cast<T>(static_cast<const std::any*>(address_));
    } else {
      return static_cast<const T&>(*static_cast<const T*>(address_));
    }
  }

 private:
  void* address_ = nullptr;
};

/// Wakes the tick loop of the tree a node belongs to; copyable, callable from any thread.
class Waker {
 public:
  Waker() = default;
  explicit Waker(std::shared_ptr<WakeSignal> signal) : signal_(std::move(signal)) {}
  void wake() const {
    if (signal_) signal_->notify();
  }

 private:
  std::shared_ptr<WakeSignal> signal_;
};

/// Storage for constants bound to ports; owned by the tree so port addresses stay valid.
struct PortConstantBase {
  virtual ~PortConstantBase() = default;
};
template <class T>
struct PortConstant final : PortConstantBase {
  T value{};
};

/// What a user node's constructor receives. Only valid during construction.
class NodeContext {
 public:
  struct Resources {
    Blackboard& blackboard;
    const NodeSpec& spec;
    const PortList& declared_ports;
    std::vector<std::unique_ptr<PortConstantBase>>& constants;
    const Clock& clock;
    const HostContext& host;
    std::shared_ptr<WakeSignal> wake;
    /// Computes the node's path when asked (only error messages and path() need it).
    std::string (*path_of)(const void* owner, std::uint32_t node);
    const void* owner;
    std::uint32_t node;
  };
  explicit NodeContext(Resources resources) : r_(std::move(resources)) {}

  std::string path() const { return r_.path_of(r_.owner, r_.node); }
  const Clock& clock() const { return r_.clock; }
  /// The host the tree runs (TreeOptions::host, else the process's hostContext()).
  const HostContext& host() const { return r_.host; }
  Waker waker() const { return Waker(r_.wake); }

  template <class T>
  InputPort<T> input(std::string_view port) const {
    const Resolved found = resolve(port, TypeTraits<T>::type, TypeTraits<T>::opaque_name, false);
    if (found.slot >= 0) return InputPort<T>(r_.blackboard.address<T>(found.slot));
    if constexpr (TypeTraits<T>::type.base == BaseType::Opaque) {
      throw std::invalid_argument(unboundMessage(port));
    } else {
      return InputPort<T>(&constant<T>(*found.constant));
    }
  }

  template <class T>
  OutputPort<T> output(std::string_view port) const {
    const Resolved found = resolve(port, TypeTraits<T>::type, TypeTraits<T>::opaque_name, true);
    if (found.slot >= 0) return OutputPort<T>(r_.blackboard.address<T>(found.slot));
    if constexpr (TypeTraits<T>::type.base == BaseType::Opaque) {
      auto box = std::make_unique<PortConstant<std::any>>();
      void* address = &box->value;
      r_.constants.push_back(std::move(box));
      return OutputPort<T>(address);
    } else {
      auto box = std::make_unique<PortConstant<T>>();
      void* address = &box->value;
      r_.constants.push_back(std::move(box));
      return OutputPort<T>(address);
    }
  }

 private:
  struct Resolved {
    std::int32_t slot = -1;
    const Value* constant = nullptr;  ///< The binding's constant or the port's default.
  };
  /// Finds the declared port and its binding, checking direction and type. Throws
  /// std::invalid_argument with the node path on any mismatch or a missing required binding.
  Resolved resolve(std::string_view port, ValueType type, std::string_view opaque_name,
                   bool writes) const;
  std::string unboundMessage(std::string_view port) const;

  template <class T>
  const T& constant(const Value& value) const {
    auto box = std::make_unique<PortConstant<T>>();
    if (const T* v = value.get<T>()) {
      box->value = *v;
    } else if constexpr (std::is_same_v<T, double>) {
      box->value = static_cast<double>(*value.get<std::int64_t>());  // int literal, float port
    }
    const T& address = box->value;
    r_.constants.push_back(std::move(box));
    return address;
  }

  Resources r_;
};

/// The one virtual interface between the engine and user code.
class UserNode {
 public:
  virtual ~UserNode() = default;
  /// Ticked while IDLE: start the work. Return RUNNING to be ticked again with onRunning().
  virtual NodeStatus onStart() = 0;
  virtual NodeStatus onRunning() = 0;
  /// The node was RUNNING and its parent halted it: stop the work. The node is IDLE after.
  virtual void onHalted() = 0;
};

/// A node that finishes within one tick: tick() returns SUCCESS or FAILURE.
class SyncActionNode : public UserNode {
 public:
  virtual NodeStatus tick() = 0;

 private:
  NodeStatus onStart() final { return tick(); }
  NodeStatus onRunning() final { return tick(); }
  void onHalted() final {}
};

/// A condition: check() true is SUCCESS, false FAILURE. Never RUNNING.
class ConditionNode : public UserNode {
 public:
  virtual bool check() = 0;

 private:
  NodeStatus onStart() final { return check() ? NodeStatus::Success : NodeStatus::Failure; }
  NodeStatus onRunning() final { return onStart(); }
  void onHalted() final {}
};

/// An action that takes several ticks: override onStart, onRunning and onHalted.
class StatefulActionNode : public UserNode {};

}  // namespace canopy::engine

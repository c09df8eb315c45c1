#include "canopy/engine/robot_directory.h"

#include <algorithm>

namespace canopy::engine {

void RobotSet::changedLocked(std::unique_lock<std::mutex>& lock) {
  version_.fetch_add(1, std::memory_order_acq_rel);
  std::vector<std::function<void()>> wakes;
  wakes.reserve(wakes_.size());
  for (const auto& [id, wake] : wakes_) wakes.push_back(wake);
  lock.unlock();
  for (const auto& wake : wakes) wake();
}

void RobotSet::add(std::string_view name) {
  std::unique_lock lock(mutex_);
  auto it = std::lower_bound(names_.begin(), names_.end(), name);
  if (it != names_.end() && *it == name) return;
  names_.insert(it, std::string(name));
  changedLocked(lock);
}

void RobotSet::remove(std::string_view name) {
  std::unique_lock lock(mutex_);
  auto it = std::lower_bound(names_.begin(), names_.end(), name);
  if (it == names_.end() || *it != name) return;
  names_.erase(it);
  changedLocked(lock);
}

void RobotSet::assign(std::vector<std::string> names) {
  std::sort(names.begin(), names.end());
  names.erase(std::unique(names.begin(), names.end()), names.end());
  std::unique_lock lock(mutex_);
  if (names == names_) return;
  names_ = std::move(names);
  changedLocked(lock);
}

std::uint64_t RobotSet::addWakeCallback(std::function<void()> wake) {
  std::lock_guard lock(mutex_);
  const std::uint64_t id = next_wake_id_++;
  wakes_.emplace(id, std::move(wake));
  return id;
}

void RobotSet::removeWakeCallback(std::uint64_t id) {
  std::lock_guard lock(mutex_);
  wakes_.erase(id);
}

std::uint64_t RobotSet::take(std::vector<std::string>& out) const {
  std::lock_guard lock(mutex_);
  out = names_;
  return version_.load(std::memory_order_acquire);
}

RobotSet& RobotDirectory::robots(std::string_view type) {
  std::lock_guard lock(mutex_);
  auto it = sets_.find(type);
  if (it == sets_.end()) it = sets_.emplace(std::string(type), std::make_unique<RobotSet>()).first;
  return *it->second;
}

namespace {

/// A non-owning view of an in-process channel's client end, so the tree can own "its" endpoint
/// while the channel outlives it (a robot that rejoins gets the same channel).
class ClientView final : public ActionClientEndpoint {
 public:
  explicit ClientView(ActionClientEndpoint& inner) : inner_(inner) {}
  ~ClientView() override { inner_.setWakeCallback({}); }
  void send(GoalMessage message) override { inner_.send(std::move(message)); }
  bool poll(ReplyMessage& out) override { return inner_.poll(out); }
  void setWakeCallback(std::function<void()> wake) override {
    inner_.setWakeCallback(std::move(wake));
  }

 private:
  ActionClientEndpoint& inner_;
};

}  // namespace

InProcessActionChannel& InProcessFleet::channel(const std::string& name) {
  std::lock_guard lock(mutex_);
  auto& slot = channels_[name];
  if (!slot) slot = std::make_unique<InProcessActionChannel>(name);
  return *slot;
}

ChannelDirectory InProcessFleet::serverDirectory(const std::vector<std::string>& names) {
  ChannelDirectory d;
  for (const std::string& name : names) d.addServer(name, channel(name).server());
  return d;
}

std::size_t InProcessFleet::clientsMade() const {
  std::lock_guard lock(mutex_);
  return clients_made_;
}

std::unique_ptr<ActionClientEndpoint> InProcessFleet::makeClient(const std::string& name) {
  InProcessActionChannel& c = channel(name);
  std::lock_guard lock(mutex_);
  ++clients_made_;
  return std::make_unique<ClientView>(c.client());
}

}  // namespace canopy::engine

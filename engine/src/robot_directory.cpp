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

}  // namespace canopy::engine

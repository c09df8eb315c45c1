#include <fmt/format.h>
#include <pthread.h>

#include <atomic>
#include <condition_variable>
#include <deque>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <mutex>
#include <optional>
#include <random>
#include <thread>
#include <utility>
#include <vector>

#include "canopy/dds/qos.h"
#include "canopy/format/channel_names.h"
#include "canopy/transport/protocol.h"
#include "canopy_actionPubSubTypes.h"
#include "participant_impl.h"
#include "wire_values.h"

namespace canopy::dds {

namespace fdds = eprosima::fastdds::dds;
using engine::GoalMessage;
using engine::GoalMessageKind;
using engine::ReplyKind;
using engine::ReplyMessage;

namespace {

constexpr const char* kCommandType = "canopy_wire::CommandSample";
constexpr const char* kStatusType = "canopy_wire::StatusSample";
constexpr const char* kStateType = "canopy_wire::StateSample";
constexpr std::uint8_t kStart = 0, kCancel = 1;
constexpr std::uint8_t kFlagResync = 1;
// Wire status codes; ServerLost is local to the client and never sent.
constexpr std::uint8_t kStatusCount = 7;
// Status instances of finished goals the server keeps latched for late joiners.
constexpr std::size_t kLatchedGoals = 8;

bool isTerminal(ReplyKind k) {
  return k != ReplyKind::Accepted && k != ReplyKind::Running;
}

// Matched-peer counts of one endpoint's writers and readers, waited on by waitFor*(): every
// one of them must have matched a peer.
struct MatchState {
  std::mutex mutex;
  std::condition_variable cv;
  int matched[3] = {0, 0, 0};
  int used = 0;

  void set(int which, int count) {
    {
      std::lock_guard lock(mutex);
      matched[which] = count;
    }
    cv.notify_all();
  }
  bool wait(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex);
    return cv.wait_for(lock, timeout, [&] {
      for (int i = 0; i < used; ++i) {
        if (matched[i] <= 0) return false;
      }
      return true;
    });
  }
};

struct WriterMatch final : fdds::DataWriterListener {
  WriterMatch(MatchState& m, int w) : match(m), which(w) {}
  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& s) override {
    match.set(which, s.current_count);
  }
  MatchState& match;
  int which;
};

// Why `values` break the contract's `types`; empty when they keep it.
std::string typeMismatch(const std::vector<format::Value>& values,
                         const std::vector<format::ValueType>& types) {
  if (values.size() != types.size()) {
    return fmt::format("{} values where the contract has {}", values.size(), types.size());
  }
  for (std::size_t k = 0; k < values.size(); ++k) {
    const auto t = values[k].type();
    if (!t || *t != types[k]) {
      return fmt::format("value {} of type {} where the contract has {}", k,
                         t ? format::typeName(*t) : "none", format::typeName(types[k]));
    }
  }
  return {};
}

// Why a sample stamped `digest` is not for an endpoint whose contract has `ours`; empty if it is.
std::string digestMismatch(std::uint64_t digest, std::uint64_t ours) {
  if (ours == 0 || digest == ours) return {};
  return fmt::format("it comes from bundle {:#018x}, this endpoint's is {:#018x}", digest, ours);
}

// The newest ids a client sent, so that a status of its session for any other id is unknown.
class SentIds {
 public:
  void add(std::uint64_t id) {
    if (contains(id)) return;
    ids_.push_back(id);
    if (ids_.size() > 256) ids_.pop_front();
  }
  bool contains(std::uint64_t id) const {
    for (auto it = ids_.rbegin(); it != ids_.rend(); ++it) {
      if (*it == id) return true;
    }
    return false;
  }

 private:
  std::deque<std::uint64_t> ids_;
};

template <class Sample>
std::uint32_t serializedSize(fdds::TypeSupport& type, Sample& sample) {
  return type.get_serialized_size_provider(&sample)();
}

}  // namespace

// ---------------------------------------------------------------------------------------------

struct DdsActionClient::Impl final : fdds::DataReaderListener {
  std::string channel;
  std::uint64_t session = 0;
  ChannelContract contract;
  DdsParticipant::Impl* participant = nullptr;
  fdds::DataWriter* command_writer = nullptr;
  fdds::DataReader* status_reader = nullptr;
  fdds::DataReader* state_reader = nullptr;
  // matched[0] the command writer, [1] the status reader, [2] the state reader
  MatchState match;
  WriterMatch writer_listener{match, 0};

  std::mutex mutex;  // guards everything below
  std::deque<ReplyMessage> replies;
  std::function<void()> wake;
  std::optional<std::uint64_t> outstanding;  // the engine's id of the goal awaiting its end
  bool resync_next = false;                  // the next START may be adopted (the first one)
  SentIds sent_ids;                          // engine ids
  TrafficCounters sent;

  void deliver(ReplyMessage reply) {
    std::function<void()> w;
    {
      std::lock_guard lock(mutex);
      if (isTerminal(reply.kind) && outstanding == reply.goal_id) outstanding.reset();
      replies.push_back(std::move(reply));
      w = wake;
    }
    if (w) w();
  }

  // The state reader's own listener: its callbacks may come before create_datareader returns,
  // so they cannot be told apart by the reader's address.
  struct StateListener final : fdds::DataReaderListener {
    explicit StateListener(Impl& i) : impl(i) {}
    void on_data_available(fdds::DataReader* reader) override { impl.takeStates(reader); }
    void on_subscription_matched(fdds::DataReader*,
                                 const fdds::SubscriptionMatchedStatus& s) override {
      impl.match.set(2, s.current_count);
    }
    Impl& impl;
  };
  StateListener state_listener{*this};

  void on_data_available(fdds::DataReader* reader) override {
    canopy_wire::StatusSample sample;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;  // an instance the server unregistered
      std::string reason;
      ReplyMessage reply;
      if ((sample.goal_id() >> 32) != session) {
        transport::logDroppedMessage(
            channel, fmt::format("status for goal {:#x} of another client", sample.goal_id()));
        continue;
      }
      if (reason = digestMismatch(sample.bundle_digest(), contract.bundle_digest);
          !reason.empty()) {
        transport::logDroppedMessage(
            channel, fmt::format("status for goal {:#x}: {}", sample.goal_id(), reason));
        continue;
      }
      if (sample.status() >= kStatusCount) {
        transport::logDroppedMessage(channel, fmt::format("unknown status {}", sample.status()));
        continue;
      }
      if (!detail::fromWire(sample.state(), reply.state, reason)) {
        transport::logDroppedMessage(channel, fmt::format("status carries {}", reason));
        continue;
      }
      reply.goal_id = sample.goal_id() & 0xffffffffu;
      reply.kind = static_cast<ReplyKind>(sample.status());
      {
        std::lock_guard lock(mutex);
        if (!sent_ids.contains(reply.goal_id)) {
          reason =
              fmt::format("status for goal {:#x}, which this client never sent", sample.goal_id());
        }
      }
      if (reason.empty() && contract.bundle_digest != 0 && !reply.state.empty()) {
        if (auto why = typeMismatch(reply.state, contract.state); !why.empty()) {
          reason = fmt::format("status for goal {:#x} carries {}", sample.goal_id(), why);
        }
      }
      if (!reason.empty()) {
        transport::logDroppedMessage(channel, reason);
        continue;
      }
      deliver(std::move(reply));
    }
  }

  // x_i of the goal the engine waits for is feedback: delivered as RUNNING with the state. State
  // samples of any other goal (the final state after its status, goals of other sessions) are
  // not: the final x_i travels with the final status.
  void takeStates(fdds::DataReader* reader) {
    canopy_wire::StateSample sample;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data || (sample.goal_id() >> 32) != session) continue;
      const std::uint64_t id = sample.goal_id() & 0xffffffffu;
      {
        std::lock_guard lock(mutex);
        if (outstanding != id) continue;
      }
      ReplyMessage reply{id, ReplyKind::Running, {}};
      std::string reason = digestMismatch(sample.bundle_digest(), contract.bundle_digest);
      if (reason.empty() && !detail::fromWire(sample.values(), reply.state, reason)) {
        reason = "it carries " + reason;
      }
      if (reason.empty() && contract.bundle_digest != 0) {
        if (auto why = typeMismatch(reply.state, contract.state); !why.empty()) {
          reason = "it carries " + why;
        }
      }
      if (!reason.empty()) {
        transport::logDroppedMessage(
            channel, fmt::format("state of goal {:#x}: {}", sample.goal_id(), reason));
        continue;
      }
      deliver(std::move(reply));
    }
  }

  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& s) override {
    match.set(1, s.current_count);
  }

  void on_liveliness_changed(fdds::DataReader*, const fdds::LivelinessChangedStatus& s) override {
    if (s.alive_count_change >= 0 || s.alive_count > 0) return;
    std::optional<std::uint64_t> lost;
    {
      std::lock_guard lock(mutex);
      lost = outstanding;
    }
    if (lost) deliver(ReplyMessage{*lost, ReplyKind::ServerLost, {}});
  }
};

DdsActionClient::DdsActionClient(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

DdsActionClient::~DdsActionClient() {
  impl_->participant->publisher->delete_datawriter(impl_->command_writer);
  impl_->participant->subscriber->delete_datareader(impl_->status_reader);
  impl_->participant->subscriber->delete_datareader(impl_->state_reader);
}

void DdsActionClient::send(GoalMessage message) {
  canopy_wire::CommandSample sample;
  sample.goal_id((impl_->session << 32) | (message.goal_id & 0xffffffffu));
  sample.bundle_digest(impl_->contract.bundle_digest);
  sample.kind(message.kind == GoalMessageKind::Goal ? kStart : kCancel);
  sample.inputs(detail::toWire(message.command));
  {
    std::lock_guard lock(impl_->mutex);
    impl_->sent_ids.add(message.goal_id);
    if (message.kind == GoalMessageKind::Goal) {
      impl_->outstanding = message.goal_id;
      if (std::exchange(impl_->resync_next, false)) sample.flags(kFlagResync);
    } else if (impl_->outstanding == message.goal_id) {
      impl_->outstanding.reset();
    }
    ++impl_->sent.messages;
    impl_->sent.bytes += serializedSize(impl_->participant->command_type, sample);
  }
  if (!impl_->command_writer->write(&sample)) {
    transport::logDroppedMessage(
        impl_->channel, fmt::format("could not write the command of goal {}", message.goal_id));
  }
}

bool DdsActionClient::poll(ReplyMessage& out) {
  std::lock_guard lock(impl_->mutex);
  if (impl_->replies.empty()) return false;
  out = std::move(impl_->replies.front());
  impl_->replies.pop_front();
  return true;
}

void DdsActionClient::setWakeCallback(std::function<void()> wake) {
  std::lock_guard lock(impl_->mutex);
  impl_->wake = std::move(wake);
}

bool DdsActionClient::waitForServer(std::chrono::milliseconds timeout) {
  return impl_->match.wait(timeout);
}

TrafficCounters DdsActionClient::sent() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->sent;
}

// ---------------------------------------------------------------------------------------------

struct DdsActionServer::Impl final : fdds::DataReaderListener {
  std::string channel;
  ChannelContract contract;
  DdsParticipant::Impl* participant = nullptr;
  fdds::DataWriter* status_writer = nullptr;
  fdds::DataWriter* state_writer = nullptr;
  fdds::DataReader* command_reader = nullptr;
  // matched[0] the status writer, [1] the command reader, [2] the state writer
  MatchState match;
  WriterMatch writer_listener{match, 0};
  WriterMatch state_listener{match, 2};

  struct Arrived {
    GoalMessage message;
    bool may_adopt = false;
  };
  std::mutex mutex;  // guards everything below
  std::deque<Arrived> goals;
  std::function<void()> wake;
  transport::ServerGoalFilter filter;
  transport::ServerResync resync;
  TrafficCounters sent;
  // Samples held for ParticipantOptions::status_coalescing: the newest non-terminal status and
  // state of each goal.
  struct Pending {
    std::uint64_t goal_id = 0;
    std::optional<std::uint8_t> status;
    std::optional<std::vector<format::Value>> state;
  };
  std::vector<Pending> pending;

  std::chrono::steady_clock::time_point flush_at;
  std::condition_variable flush_cv;
  bool stopping = false;
  std::thread flusher;  // writes `pending` when its window ends

  void on_data_available(fdds::DataReader* reader) override {
    canopy_wire::CommandSample sample;
    fdds::SampleInfo info;
    bool any = false;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      if (sample.kind() != kStart && sample.kind() != kCancel) {
        transport::logDroppedMessage(channel, fmt::format("command {} has unknown kind {}",
                                                          sample.goal_id(), sample.kind()));
        continue;
      }
      GoalMessage goal;
      std::string reason = digestMismatch(sample.bundle_digest(), contract.bundle_digest);
      if (reason.empty() && !detail::fromWire(sample.inputs(), goal.command, reason)) {
        reason = "it carries " + reason;
      }
      if (reason.empty() && contract.bundle_digest != 0 && sample.kind() == kStart) {
        if (auto why = typeMismatch(goal.command, contract.command); !why.empty()) {
          reason = "it carries " + why;
        }
      }
      if (!reason.empty()) {
        transport::logDroppedMessage(
            channel, fmt::format("command of goal {:#x}: {}", sample.goal_id(), reason));
        continue;
      }
      goal.goal_id = sample.goal_id();
      goal.kind = sample.kind() == kStart ? GoalMessageKind::Goal : GoalMessageKind::Cancel;
      std::lock_guard lock(mutex);
      goals.push_back(Arrived{std::move(goal), (sample.flags() & kFlagResync) != 0});
      any = true;
    }
    std::function<void()> w;
    {
      std::lock_guard lock(mutex);
      w = wake;
    }
    if (any && w) w();
  }

  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& s) override {
    match.set(1, s.current_count);
  }

  /// What the server last wrote for one goal, so that each topic is written on change only.
  struct Latched {
    std::uint64_t goal_id = 0;
    std::optional<std::uint8_t> status;
    std::optional<std::vector<format::Value>> state;
  };
  /// Writes the status and the state of one reply where they changed; `mutex` held.
  void write(const ReplyMessage& message);
  void writeStatus(std::uint64_t goal_id, std::uint8_t status,
                   const std::vector<format::Value>& state);
  void writeState(std::uint64_t goal_id, const std::vector<format::Value>& values);
  Pending& pendingOf(std::uint64_t goal_id);
  void armFlush();
  void flushPending();  // `mutex` held
  void flushLoop();
  Latched& latch(std::uint64_t goal_id);

  std::deque<Latched> latched;   // instances still registered, oldest first
  std::vector<Latched> retired;  // instances to unregister with the held samples
};

// Keeps the status and state of the newest kLatchedGoals goals; older instances are unregistered
// so that a long-running server's writer histories stay bounded.
DdsActionServer::Impl::Latched& DdsActionServer::Impl::latch(std::uint64_t goal_id) {
  for (auto it = latched.rbegin(); it != latched.rend(); ++it) {
    if (it->goal_id == goal_id) return *it;
  }
  latched.push_back(Latched{goal_id, {}, {}});
  if (latched.size() > kLatchedGoals) {
    // Unregistering writes a sample too: done with the held samples, off the result's path.
    if (retired.empty() && pending.empty()) armFlush();
    retired.push_back(std::move(latched.front()));
    latched.pop_front();
  }
  return latched.back();
}

DdsActionServer::DdsActionServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

DdsActionServer::~DdsActionServer() {
  {
    std::lock_guard lock(impl_->mutex);
    impl_->stopping = true;
  }
  impl_->flush_cv.notify_all();
  if (impl_->flusher.joinable()) impl_->flusher.join();
  impl_->participant->publisher->delete_datawriter(impl_->status_writer);
  impl_->participant->publisher->delete_datawriter(impl_->state_writer);
  impl_->participant->subscriber->delete_datareader(impl_->command_reader);
}

void DdsActionServer::Impl::writeState(std::uint64_t goal_id,
                                       const std::vector<format::Value>& values) {
  canopy_wire::StateSample sample;
  sample.goal_id(goal_id);
  sample.bundle_digest(contract.bundle_digest);
  sample.values(detail::toWire(values));
  ++sent.messages;
  sent.bytes += serializedSize(participant->state_type, sample);
  if (!state_writer->write(&sample)) {
    transport::logDroppedMessage(channel,
                                 fmt::format("could not write the state of goal {:#x}", goal_id));
  }
}

void DdsActionServer::Impl::writeStatus(std::uint64_t goal_id, std::uint8_t status,
                                        const std::vector<format::Value>& state) {
  canopy_wire::StatusSample sample;
  sample.goal_id(goal_id);
  sample.bundle_digest(contract.bundle_digest);
  sample.status(status);
  if (!state.empty()) sample.state(detail::toWire(state));
  ++sent.messages;
  sent.bytes += serializedSize(participant->status_type, sample);
  if (!status_writer->write(&sample)) {
    transport::logDroppedMessage(channel,
                                 fmt::format("could not write the status of goal {:#x}", goal_id));
  }
}

DdsActionServer::Impl::Pending& DdsActionServer::Impl::pendingOf(std::uint64_t goal_id) {
  for (Pending& p : pending) {
    if (p.goal_id == goal_id) return p;
  }
  if (pending.empty() && retired.empty()) armFlush();
  pending.push_back(Pending{goal_id, {}, {}});
  return pending.back();
}

void DdsActionServer::Impl::armFlush() {
  flush_at = std::chrono::steady_clock::now() + participant->coalescing;
  flush_cv.notify_all();
}

void DdsActionServer::Impl::flushPending() {
  for (const Pending& p : pending) {
    if (p.status) writeStatus(p.goal_id, *p.status, {});
    if (p.state) writeState(p.goal_id, *p.state);
  }
  pending.clear();
  for (const Latched& old : retired) {
    if (old.status) {
      canopy_wire::StatusSample status;
      status.goal_id(old.goal_id);
      status_writer->unregister_instance(&status, fdds::HANDLE_NIL);
    }
    if (old.state) {
      canopy_wire::StateSample state;
      state.goal_id(old.goal_id);
      state_writer->unregister_instance(&state, fdds::HANDLE_NIL);
    }
  }
  retired.clear();
}

void DdsActionServer::Impl::flushLoop() {
  std::unique_lock lock(mutex);
  while (!stopping) {
    if (pending.empty() && retired.empty()) {
      flush_cv.wait(lock);
    } else if (flush_cv.wait_until(lock, flush_at) == std::cv_status::timeout) {
      if (std::chrono::steady_clock::now() >= flush_at) flushPending();
    }
  }
  flushPending();
}

// Each topic is written on change only: a RUNNING already written is not written again (a
// RUNNING reply with a state is feedback, for the state topic only), and the state topic gets x_i
// when it differs from what this goal last had there. A final status (the result, with x_i) is
// written at once and replaces the goal's held status; ACCEPTED, RUNNING and state samples are
// held for ParticipantOptions::status_coalescing (written at once when it is 0), and only the
// newest of each per goal is written.
void DdsActionServer::Impl::write(const ReplyMessage& message) {
  Latched& l = latch(message.goal_id);
  const auto status = static_cast<std::uint8_t>(message.kind);
  const bool changed = !(message.kind == ReplyKind::Running && l.status == status);
  if (changed) {
    l.status = status;
    if (isTerminal(message.kind)) {
      for (Pending& p : pending) {
        if (p.goal_id == message.goal_id) p.status.reset();
      }
      writeStatus(message.goal_id, status, message.state);
    } else {
      pendingOf(message.goal_id).status = status;
    }
  }
  if (!message.state.empty() && l.state != message.state) {
    l.state = message.state;
    pendingOf(message.goal_id).state = message.state;
  }
  if (participant->coalescing.count() == 0) flushPending();
}

void DdsActionServer::send(ReplyMessage message) {
  std::lock_guard lock(impl_->mutex);
  std::vector<ReplyMessage> mirrors;
  impl_->resync.replied(message, mirrors);
  impl_->write(message);
  for (const auto& m : mirrors) impl_->write(m);
}

bool DdsActionServer::poll(GoalMessage& out) {
  for (;;) {
    std::string reason;
    transport::ServerGoalFilter::Verdict verdict;
    std::lock_guard lock(impl_->mutex);
    if (impl_->goals.empty()) return false;
    out = std::move(impl_->goals.front().message);
    const bool may_adopt = impl_->goals.front().may_adopt;
    impl_->goals.pop_front();
    verdict = impl_->filter.admit(out, reason);
    if (verdict == transport::ServerGoalFilter::Verdict::Deliver) {
      if (out.kind == GoalMessageKind::Cancel) {
        impl_->resync.translateCancel(out);
        return true;
      }
      ReplyMessage mirror;
      if (!impl_->resync.adopt(out, may_adopt, mirror, reason)) return true;
      transport::logChannelNote(impl_->channel, reason);
      impl_->write(mirror);
      continue;
    }
    transport::logDroppedMessage(impl_->channel, reason);
    if (verdict == transport::ServerGoalFilter::Verdict::AnswerCanceled) {
      impl_->write(ReplyMessage{out.goal_id, ReplyKind::Canceled, {}});
    }
  }
}

void DdsActionServer::setWakeCallback(std::function<void()> wake) {
  std::lock_guard lock(impl_->mutex);
  impl_->wake = std::move(wake);
}

bool DdsActionServer::waitForClient(std::chrono::milliseconds timeout) {
  return impl_->match.wait(timeout);
}

TrafficCounters DdsActionServer::sent() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->sent;
}

// ---------------------------------------------------------------------------------------------

std::unique_ptr<DdsActionClient> DdsParticipant::makeClient(const std::string& channel,
                                                            ClientOptions options,
                                                            ChannelContract contract) {
  auto impl = std::make_unique<DdsActionClient::Impl>();
  impl->channel = channel;
  impl->contract = std::move(contract);
  impl->participant = impl_.get();
  std::uint32_t session = options.session;
  while (session == 0) session = std::random_device{}();
  impl->session = session;
  impl->resync_next = options.resync;
  const format::ChannelTopics topics = format::channelTopics(channel);
  auto* command = impl_->topic(topics.command, kCommandType);
  auto* status = impl_->topic(topics.status, kStatusType);
  auto* state = impl_->topic(topics.state, kStateType);
  impl->match.used = 3;
  impl->command_writer = impl_->publisher->create_datawriter(command, actionWriterQos(impl_->lease),
                                                             &impl->writer_listener);
  impl->status_reader =
      impl_->subscriber->create_datareader(status, actionReaderQos(impl_->lease), impl.get());
  impl->state_reader = impl_->subscriber->create_datareader(state, actionReaderQos(impl_->lease),
                                                            &impl->state_listener);
  if (!impl->command_writer || !impl->status_reader || !impl->state_reader) {
    throw std::runtime_error(fmt::format("cannot create the DDS client of '{}'", channel));
  }
  return std::make_unique<DdsActionClient>(std::move(impl));
}

std::unique_ptr<DdsActionServer> DdsParticipant::makeServer(const std::string& channel,
                                                            ChannelContract contract) {
  auto impl = std::make_unique<DdsActionServer::Impl>();
  impl->channel = channel;
  impl->contract = std::move(contract);
  impl->participant = impl_.get();
  const format::ChannelTopics topics = format::channelTopics(channel);
  auto* command = impl_->topic(topics.command, kCommandType);
  auto* status = impl_->topic(topics.status, kStatusType);
  auto* state = impl_->topic(topics.state, kStateType);
  impl->match.used = 3;
  impl->status_writer = impl_->publisher->create_datawriter(status, actionWriterQos(impl_->lease),
                                                            &impl->writer_listener);
  impl->state_writer = impl_->publisher->create_datawriter(state, actionWriterQos(impl_->lease),
                                                           &impl->state_listener);
  impl->command_reader =
      impl_->subscriber->create_datareader(command, actionReaderQos(impl_->lease), impl.get());
  if (!impl->status_writer || !impl->state_writer || !impl->command_reader) {
    throw std::runtime_error(fmt::format("cannot create the DDS server of '{}'", channel));
  }
  impl->flusher = std::thread([server = impl.get()] {
    pthread_setname_np(pthread_self(), "canopy-flush");
    server->flushLoop();
  });
  return std::make_unique<DdsActionServer>(std::move(impl));
}

}  // namespace canopy::dds

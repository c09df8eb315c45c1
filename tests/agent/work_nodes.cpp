// The agents tests' node plugin: a robot action that takes a while and says on stdout when it
// starts, finishes and is halted, and a planner action that prints a note. The tests read these
// lines from the agent processes to see what the fleet did.
//
//   work start LABEL | work done LABEL | work halted LABEL      (Work, on a robot)
//   note TEXT                                                   (Note, anywhere)
//   work participant domain=D   (once, when the first Work is built: the agent's shared
//                                participant, canopy/dds/process_participant.h, is visible)

#include <fmt/format.h>

#include <cstdio>

#include "canopy/dds/process_participant.h"
#include "canopy/engine/registry.h"

namespace canopy::tests {

using namespace canopy::format;
using namespace canopy::engine;

namespace {
void say(const std::string& line) {
  fmt::print("{}\n", line);
  std::fflush(stdout);
}
}  // namespace

class Work final : public StatefulActionNode {
 public:
  static constexpr std::string_view kLabel = "label";
  static constexpr std::string_view kDuration = "duration";
  static constexpr std::string_view kDescription = "Works for `duration`, then succeeds.";
  static PortList providedPorts() {
    return {inputPort<std::string>(kLabel, "what the lines on stdout call this work"),
            inputPort<Duration>(kDuration, "how long the work takes")};
  }
  explicit Work(const NodeContext& ctx)
      : label_(ctx.input<std::string>(kLabel)),
        duration_(ctx.input<Duration>(kDuration)),
        clock_(ctx.clock()) {
    static const bool kOnce = [] {
      const auto participant = dds::processParticipant();
      if (participant) say(fmt::format("work participant domain={}", participant->domain()));
      return true;
    }();
    (void)kOnce;
  }

  NodeStatus onStart() override {
    started_ = clock_.now();
    say("work start " + label_.get());
    return onRunning();
  }
  NodeStatus onRunning() override {
    if (clock_.now() - started_ < duration_.get()) return NodeStatus::Running;
    say("work done " + label_.get());
    return NodeStatus::Success;
  }
  void onHalted() override { say("work halted " + label_.get()); }

 private:
  InputPort<std::string> label_;
  InputPort<Duration> duration_;
  const Clock& clock_;
  Duration started_{0};
};

class Note final : public SyncActionNode {
 public:
  static constexpr std::string_view kText = "text";
  static constexpr std::string_view kDescription = "Prints `note TEXT` on stdout.";
  static PortList providedPorts() { return {inputPort<std::string>(kText, "what to print")}; }
  explicit Note(const NodeContext& ctx) : text_(ctx.input<std::string>(kText)) {}
  NodeStatus tick() override {
    say("note " + text_.get());
    return NodeStatus::Success;
  }

 private:
  InputPort<std::string> text_;
};

CANOPY_REGISTER_NODE(Work, "Work", Robot);
CANOPY_REGISTER_NODE(Note, "Note", Any);

}  // namespace canopy::tests

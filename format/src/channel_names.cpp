#include "canopy/format/channel_names.h"

#include <fmt/format.h>

namespace canopy::format {
namespace {

bool isDigit(char c) {
  return c >= '0' && c <= '9';
}

bool isAlnum(char c) {
  return isDigit(c) || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z');
}

}  // namespace

std::string channelName(std::string_view host, std::string_view token) {
  return fmt::format("/{}/{}", host, token);
}

std::string eachRobotChannelName(std::string_view token) {
  return fmt::format("~/{}", token);
}

std::string robotChannelName(std::string_view name, std::string_view robot) {
  if (!name.starts_with('~')) return std::string(name);
  std::string out;
  out.reserve(name.size() + robot.size());
  out.push_back('/');
  out.append(robot);
  out.append(name.substr(1));
  return out;
}

ChannelTopics channelTopics(std::string_view channel) {
  return {fmt::format("{}/command", channel), fmt::format("{}/state", channel),
          fmt::format("{}/status", channel)};
}

std::string invalidTopicTokenReason(std::string_view token) {
  if (token.empty()) return "it is empty";
  if (isDigit(token[0])) return "it starts with a digit";
  for (char c : token) {
    if (!isAlnum(c) && c != '_') {
      return fmt::format("it contains `{}`; topic names allow letters, digits and underscores", c);
    }
  }
  if (token.find("__") != std::string_view::npos) return "it contains a double underscore `__`";
  if (token.back() == '_') return "it ends with an underscore";
  return {};
}

}  // namespace canopy::format

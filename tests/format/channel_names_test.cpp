#include "canopy/format/channel_names.h"

#include <gtest/gtest.h>

namespace canopy::format {
namespace {

TEST(ChannelNames, AChannelHasThreeTopicsUnderItsName) {
  EXPECT_EQ(channelName("r1", "navigate"), "/r1/navigate");
  EXPECT_EQ(eachRobotChannelName("spin"), "~/spin");
  EXPECT_EQ(channelTopics("/r1/navigate"),
            (ChannelTopics{"/r1/navigate/command", "/r1/navigate/state", "/r1/navigate/status"}));
}

TEST(ChannelNames, EachRobotOfAForEachGetsItsOwnChannel) {
  EXPECT_EQ(robotChannelName(eachRobotChannelName("go_to"), "t7"), "/t7/go_to");
  EXPECT_EQ(robotChannelName("/r1/go_to", "t7"), "/r1/go_to");
  EXPECT_EQ(channelTopics(robotChannelName("~/go_to", "t7")).status, "/t7/go_to/status");
}

TEST(ChannelNames, TokensFollowTheRosRules) {
  EXPECT_EQ(invalidTopicTokenReason("r1"), "");
  EXPECT_EQ(invalidTopicTokenReason("_private"), "");
  EXPECT_EQ(invalidTopicTokenReason("compute_path_to_pose"), "");
  EXPECT_EQ(invalidTopicTokenReason("scout__1"), "it contains a double underscore `__`");
  EXPECT_EQ(invalidTopicTokenReason("1robot"), "it starts with a digit");
  EXPECT_EQ(invalidTopicTokenReason("a-b"),
            "it contains `-`; topic names allow letters, digits and underscores");
  EXPECT_EQ(invalidTopicTokenReason("r\xc3\xa9"),
            "it contains `\xc3`; topic names allow letters, digits and underscores");
  EXPECT_EQ(invalidTopicTokenReason("go_"), "it ends with an underscore");
  EXPECT_EQ(invalidTopicTokenReason(""), "it is empty");
}

}  // namespace
}  // namespace canopy::format

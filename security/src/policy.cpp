#include "canopy/security/policy.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>

#include "canopy/format/channel_names.h"
#include "canopy/format/xml.h"

namespace canopy::security {

namespace {

/// Every domain an agent may be given (`--domain`, 0-232).
constexpr std::string_view kDomains = "<id_range><min>0</min><max>232</max></id_range>";
/// The simulator's telemetry topic (sim/telemetry): robots publish their state and read their
/// neighbours'.
constexpr std::string_view kSimTelemetryTopic = "/sim_state";
constexpr std::string_view kPresencePrefix = "canopy/presence/";

/// Topics one grant allows in one partition pattern.
struct Criteria {
  std::vector<std::string> topics;
  std::string partition;
};

void addTopic(std::vector<std::string>& topics, std::string topic) {
  if (std::find(topics.begin(), topics.end(), topic) == topics.end()) {
    topics.push_back(std::move(topic));
  }
}

struct Grant {
  const Identity* identity = nullptr;
  std::vector<Criteria> publish;
  std::vector<Criteria> subscribe;
};

void writeCriteria(std::string& out, std::string_view element, const Criteria& c) {
  if (c.topics.empty()) return;
  out += fmt::format("        <{}>\n          <topics>\n", element);
  for (const auto& t : c.topics)
    out += fmt::format("            <topic>{}</topic>\n", format::xmlEscape(t));
  out += "          </topics>\n          <partitions>\n";
  out += fmt::format("            <partition>{}</partition>\n", format::xmlEscape(c.partition));
  out += fmt::format("          </partitions>\n        </{}>\n", element);
}

std::string permissionsXml(const Grant& g) {
  std::string out =
      "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
      "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
      "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-Security/20170801/"
      "omg_shared_ca_permissions.xsd\">\n"
      "  <permissions>\n";
  out += fmt::format("    <grant name=\"{}\">\n", format::xmlEscape(g.identity->name));
  out += fmt::format("      <subject_name>{}</subject_name>\n",
                     format::xmlEscape(g.identity->subject));
  out += fmt::format(
      "      <validity>\n        <not_before>{}</not_before>\n        <not_after>{}</not_after>\n"
      "      </validity>\n",
      g.identity->not_before, g.identity->not_after);
  out += fmt::format("      <allow_rule>\n        <domains>{}</domains>\n", kDomains);
  for (const auto& c : g.publish) writeCriteria(out, "publish", c);
  for (const auto& c : g.subscribe) writeCriteria(out, "subscribe", c);
  out +=
      "      </allow_rule>\n"
      "      <default>DENY</default>\n"
      "    </grant>\n"
      "  </permissions>\n"
      "</dds>\n";
  return out;
}

bool isOpenChannel(const format::BundleChannel& c) {
  return !c.name.empty() && c.name.front() == '~';
}

/// `/*/go_to/command` for the open channel `~/go_to`: any robot's instance of it.
std::string anyRobotTopic(const format::BundleChannel& c, std::string_view kind) {
  return fmt::format("/*{}/{}", c.name.substr(1), kind);
}

/// The grant of a robot (named, or `robot` of an open type): what it serves, its presence,
/// telemetry.
Grant robotGrant(const Identity& id, const std::vector<const format::BundleChannel*>& served,
                 const std::string& bundle_partition) {
  Grant g{&id, {{{}, bundle_partition}, {{}, "*"}}, {{{}, bundle_partition}, {{}, "*"}}};
  for (const format::BundleChannel* c : served) {
    const format::ChannelTopics topics =
        format::channelTopics(format::robotChannelName(c->name, id.name));
    addTopic(g.subscribe[0].topics, topics.command);
    addTopic(g.publish[0].topics, topics.state);
    addTopic(g.publish[0].topics, topics.status);
  }
  const std::vector<std::string> presence = presenceTopics(false, id.name);
  addTopic(g.publish[1].topics, presence[0]);
  addTopic(g.publish[1].topics, presence[2]);
  addTopic(g.subscribe[1].topics, presence[1]);
  addTopic(g.subscribe[1].topics, presence[2]);
  addTopic(g.publish[1].topics, std::string(kSimTelemetryTopic));
  addTopic(g.subscribe[1].topics, std::string(kSimTelemetryTopic));
  return g;
}

}  // namespace

std::vector<std::string> presenceTopics(bool planner, const std::string& host) {
  const std::string planners = std::string(kPresencePrefix) + "planners";
  const std::string robots = std::string(kPresencePrefix) + "robots";
  // Written, read, and the host's own (both): transport/dds/src/presence.cpp.
  return {planner ? planners : robots, planner ? robots : planners,
          std::string(kPresencePrefix) + "host/" + host};
}

std::string governanceXml() {
  // Measured and decided in docs/performance.md ("DDS Security"): encrypting the data (and the
  // submessages around it) is what keeps one robot from reading another's goals; discovery and
  // liveliness are encrypted so that a listener learns no topic names; whole RTPS messages are
  // encrypted too, which also hides who acknowledges what, at no cost measurable against signing
  // them.
  return fmt::format(
      "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
      "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
      "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-Security/20170801/"
      "omg_shared_ca_governance.xsd\">\n"
      "  <domain_access_rules>\n"
      "    <domain_rule>\n"
      "      <domains>{}</domains>\n"
      "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
      "      <enable_join_access_control>true</enable_join_access_control>\n"
      "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
      "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
      "      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>\n"
      "      <topic_access_rules>\n"
      "        <topic_rule>\n"
      "          <topic_expression>*</topic_expression>\n"
      "          <enable_discovery_protection>true</enable_discovery_protection>\n"
      "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
      "          <enable_read_access_control>true</enable_read_access_control>\n"
      "          <enable_write_access_control>true</enable_write_access_control>\n"
      "          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>\n"
      "          <data_protection_kind>ENCRYPT</data_protection_kind>\n"
      "        </topic_rule>\n"
      "      </topic_access_rules>\n"
      "    </domain_rule>\n"
      "  </domain_access_rules>\n"
      "</dds>\n",
      kDomains);
}

SecurityPolicy derivePolicy(const format::BundleManifest& manifest, const std::string& digest,
                            const std::vector<Identity>& identities) {
  SecurityPolicy policy;
  policy.governance = governanceXml();
  // agent/src/bundle_identity.cpp: `<partition>.bundle-<16 hex digits>`.
  const std::string bundle_partition = fmt::format("*.bundle-{}", digest.substr(0, 16));
  std::map<std::string, const Identity*, std::less<>> by_name;
  for (const Identity& id : identities) by_name[id.name] = &id;
  std::map<std::string, const format::BundleHost*, std::less<>> hosts;
  for (const auto& h : manifest.hosts) hosts[h.name] = &h;

  auto problem = [&](const std::string& host, std::string message) {
    policy.problems.push_back({host, std::move(message)});
  };
  // Channels each server serves, and the rules' check of every channel's two ends.
  std::map<std::string, std::vector<const format::BundleChannel*>, std::less<>> served;
  for (const auto& c : manifest.channels) {
    const auto client = hosts.find(c.client);
    if (client == hosts.end() || client->second->kind != "planner") {
      problem(c.client, fmt::format("`{}` is the client of channel {}, but only the planner may "
                                    "publish a command topic ({})",
                                    c.client, c.name, c.command_topic));
    }
    const auto server = hosts.find(c.server);
    if (isOpenChannel(c)) {
      served[c.server].push_back(&c);
    } else if (server == hosts.end() || server->second->kind != "robot" ||
               c.command_topic.rfind("/" + c.server + "/", 0) != 0) {
      problem(c.server, fmt::format("`{}` serves channel {}, but a host may serve only its own "
                                    "robot's channels (/<robot>/...)",
                                    c.server, c.name));
    } else {
      served[c.server].push_back(&c);
    }
  }

  for (const auto& h : manifest.hosts) {
    const auto found = by_name.find(h.name);
    if (found == by_name.end()) {
      problem(h.name, fmt::format("no certificate was issued for host `{}` (canopy keys issue "
                                  "KEYS --host {})",
                                  h.name, h.name));
      continue;
    }
    const Identity& id = *found->second;
    if (id.observer) {
      problem(h.name, fmt::format("the certificate of `{}` is an observer's, but `{}` is a host "
                                  "of the program; revoke it and issue it without --observer",
                                  h.name, h.name));
      continue;
    }
    if (!id.robot_type.empty()) {
      problem(h.name, fmt::format("the certificate of `{}` is a joining robot's (type {}), but "
                                  "`{}` is a named host of the program; revoke it and issue it "
                                  "without --robot-type",
                                  h.name, id.robot_type, h.name));
      continue;
    }
    if (h.kind == "planner") {
      Grant g{&id, {{{}, bundle_partition}, {{}, "*"}}, {{{}, bundle_partition}, {{}, "*"}}};
      for (const auto& c : manifest.channels) {
        if (c.client != h.name) continue;
        if (isOpenChannel(c)) {
          addTopic(g.publish[0].topics, anyRobotTopic(c, "command"));
          addTopic(g.subscribe[0].topics, anyRobotTopic(c, "state"));
          addTopic(g.subscribe[0].topics, anyRobotTopic(c, "status"));
        } else {
          addTopic(g.publish[0].topics, c.command_topic);
          addTopic(g.subscribe[0].topics, c.state_topic);
          addTopic(g.subscribe[0].topics, c.status_topic);
        }
      }
      const std::vector<std::string> presence = presenceTopics(true, h.name);
      addTopic(g.publish[1].topics, presence[0]);
      addTopic(g.publish[1].topics, presence[2]);
      addTopic(g.subscribe[1].topics, presence[1]);
      addTopic(g.subscribe[1].topics, presence[2]);
      policy.permissions.push_back({h.name, permissionsXml(g)});
    } else {
      policy.permissions.push_back(
          {h.name, permissionsXml(robotGrant(id, served[h.name], bundle_partition))});
    }
  }

  // Observers: telemetry only, in any region partition.
  for (const Identity& id : identities) {
    if (!id.observer || hosts.count(id.name) > 0) continue;
    Grant g{&id, {}, {{{std::string(kSimTelemetryTopic)}, "*"}}};
    policy.permissions.push_back({id.name, permissionsXml(g)});
  }

  // Robots of open types: one document per issued certificate of the type.
  for (const auto& type : manifest.robot_types) {
    if (!type.open) continue;
    const auto& channels = served["each_" + type.name];
    for (const Identity& id : identities) {
      if (id.robot_type != type.name || hosts.count(id.name) > 0) continue;
      policy.permissions.push_back(
          {id.name, permissionsXml(robotGrant(id, channels, bundle_partition))});
    }
  }
  return policy;
}

}  // namespace canopy::security

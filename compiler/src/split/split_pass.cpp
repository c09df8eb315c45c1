#include "canopy/compiler/split/split_pass.h"

#include <set>

#include "canopy/compiler/split/blackboard_access.h"
#include "canopy/format/channel_names.h"

namespace canopy::split {

namespace {

bool isCall(const Node& n) {
  return n.kind == IrNodeKind::Subtree || n.kind == IrNodeKind::Action ||
         n.kind == IrNodeKind::Condition;
}

}  // namespace

void SplitPass::run() {
  servers_.clear();
  servers_.resize(program_.hosts.size());
  program_.trees.clear();
  for (HostId h = 0; h < program_.hosts.size(); ++h) program_.trees.push_back(HostTree{h, nullptr});
  if (program_.instantiated) {
    process(program_.instantiated, kPlannerHost);
    program_.trees[kPlannerHost].root = std::move(program_.instantiated);
  }
  for (HostId h = 1; h < program_.hosts.size(); ++h) program_.trees[h].root = robotRoot(h);
  program_.recoveries.clear();
}

void SplitPass::process(NodePtr& slot, HostId parent_host) {
  HostId host = hosts_.host(*slot);
  if (host == parent_host) {
    for (NodePtr& c : slot->children) process(c, host);
    return;
  }
  program_.channels.push_back(makeChannel(*slot, parent_host, host));
  int index = static_cast<int>(program_.channels.size() - 1);
  for (NodePtr& c : slot->children) process(c, host);
  NodePtr client = newNode(IrNodeKind::ActionClient, *slot);
  client->channel = index;
  NodePtr server = newNode(IrNodeKind::ActionServer, *slot);
  server->channel = index;
  server->instance = slot->instance;
  if (isCall(*slot)) slot->ports_from_channel = index;
  server->children.push_back(std::move(slot));
  servers_[host].push_back(std::move(server));
  slot = std::move(client);
}

NodePtr SplitPass::newNode(IrNodeKind kind, const Node& like) {
  auto n = std::make_unique<Node>(kind, like.range);
  n->id = program_.node_count++;
  n->doc = like.doc;
  n->instance = like.instance;
  return n;
}

namespace {

void addField(std::vector<Field>& fields, Field f) {
  for (const Field& g : fields) {
    if (g.name == f.name) return;
  }
  fields.push_back(std::move(f));
}

}  // namespace

Channel SplitPass::makeChannel(const Node& cut, HostId client, HostId server) {
  Channel ch;
  ch.index = static_cast<std::uint32_t>(program_.channels.size() + 1);
  ch.client = client;
  ch.server = server;
  ch.range = cut.range;
  ch.label = splitLabel(cut);
  std::string token = topicToken(ch.label);
  // Channel names are numbered per namespace. A `for each` over a type puts its servers in
  // every robot's namespace (`~/` becomes `/r1/`), so a named robot of that type shares one
  // numbering with the type's `each_` host: `/r1/spin` and `~/spin_2`, never two `/r1/spin`.
  HostId group = server;
  if (program_.hosts.at(server).kind == HostKind::Robot) {
    for (HostId h = 0; h < program_.hosts.size(); ++h) {
      if (program_.hosts[h].kind == HostKind::EachRobot &&
          program_.hosts[h].robot_type == program_.hosts[server].robot_type) {
        group = h;
      }
    }
  }
  int uses = ++token_uses_[{group, token}];
  ch.name = uses == 1 ? token : token + "_" + std::to_string(uses);
  ch.channel_name = topicPrefix(program_.hosts.at(server), ch.name);
  format::ChannelTopics topics = format::channelTopics(ch.channel_name);
  ch.command_topic = std::move(topics.command);
  ch.state_topic = std::move(topics.state);
  ch.status_topic = std::move(topics.status);

  // A call's arguments are evaluated by the client and travel as its ports. An output
  // parameter is the caller's variable (unsplit it aliases it), so its current value travels
  // in the command too: the server's slot starts as the caller's value, and a run that reads
  // it first, or never writes it, sees and copies back that value, not a stale one.
  if (isCall(cut)) {
    for (const PortBinding& a : cut.args) {
      if (!a.value || a.type.kind == TypeKind::Robot || a.type.kind == TypeKind::Opaque) continue;
      Field f{a.port, a.type, a.value, cut.instance};
      if (a.output) addField(ch.state, f);
      addField(ch.command, std::move(f));
    }
  }
  std::set<std::uint32_t> inside;
  forEachNode(cut, [&inside](const Node& n) {
    if (n.kind == IrNodeKind::Subtree) inside.insert(n.body_instance);
  });
  std::vector<Access> accesses;
  if (isCall(cut)) {
    for (const NodePtr& c : cut.children) {
      std::vector<Access> more = blackboardAccesses(*c);
      accesses.insert(accesses.end(), more.begin(), more.end());
    }
  } else {
    accesses = blackboardAccesses(cut);
  }
  for (const Access& a : accesses) {
    if (a.var.instance != 0 && inside.count(a.var.instance)) continue;
    // SplitChecks (E0402) made sure an opaque variable is used on one host only: it lives on
    // the server, whichever scope declares it, and never travels.
    if (a.var.symbol->type.kind == TypeKind::Opaque) continue;
    // A variable S may write comes back in the state whether or not this run wrote it, so
    // its current value travels in the command too: an unwritten one comes back unchanged.
    Field f{a.var.symbol->name, a.var.symbol->type, a.at, a.var.instance};
    if (a.write) addField(ch.state, f);
    addField(ch.command, std::move(f));
  }
  return ch;
}

NodePtr SplitPass::robotRoot(HostId h) {
  std::vector<NodePtr>& servers = servers_[h];
  NodePtr& recovery = program_.recoveries.at(h);
  if (servers.empty()) return nullptr;
  NodePtr root;
  if (servers.size() == 1) {
    root = std::move(servers[0]);
  } else {
    root = newNode(IrNodeKind::ServerSet, *servers[0]);
    root->range = {};
    root->doc.clear();
    for (NodePtr& s : servers) root->children.push_back(std::move(s));
  }
  if (!recovery) return root;
  process(recovery, h);
  NodePtr fallback = newNode(IrNodeKind::Composite, *recovery);
  fallback->range = {};
  fallback->doc.clear();
  fallback->composite = ast::CompositeKind::Fallback;
  fallback->children.push_back(std::move(root));
  fallback->children.push_back(std::move(recovery));
  return fallback;
}

}  // namespace canopy::split

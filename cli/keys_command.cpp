// `canopy keys`: a fleet's certificate authority, host certificates and revocation list
// (canopy/security/keys.h, docs/security.md).

#include <fmt/format.h>

#include <iostream>

#include "canopy/security/keys.h"
#include "commands.h"

namespace canopy::cli {

namespace {

constexpr int kMaxDays = 36500;

void printIdentity(const security::Identity& id) {
  fmt::print("{}  serial {}  valid {} to {} UTC\n", id.subject, id.serial, id.not_before,
             id.not_after);
}

}  // namespace

Command addKeys(CLI::App& app) {
  auto* cmd = app.add_subcommand("keys", "Make a fleet's keys: CA, host certificates, CRL");
  cmd->require_subcommand(1);
  cmd->footer(
      "Keys are ECDSA P-256, written mode 0600; DIR/ca.key.pem signs everything, keep it off\n"
      "the robots. docs/security.md.\n"
      "Examples:\n"
      "  canopy keys init keys/\n"
      "  canopy keys issue keys/ --host r1 --days 90\n"
      "  canopy keys issue keys/ --robot-type Turtle --name t7\n"
      "  canopy keys issue keys/ --observer monitor     (canopy sim's telemetry reader)\n"
      "  canopy keys revoke keys/ --host r1\n"
      "  canopy compile --secure keys/ patrol.task -o patrol/");
  struct Options {
    std::string dir, host, robot_type, name, observer, organization = "canopy fleet";
    int days = 365;
    int ca_days = 3650;
  };
  auto o = std::make_shared<Options>();

  auto* init = cmd->add_subcommand("init", "Make a fleet CA and an empty CRL in DIR");
  init->add_option("dir", o->dir, "The keys directory (created)")->required();
  init->add_option("--organization", o->organization, "The subjects' O (default: canopy fleet)");
  init->add_option("--days", o->ca_days, "The CA's validity in days (default 3650)")
      ->check(CLI::Range(1, kMaxDays));

  auto* issue = cmd->add_subcommand("issue", "A host key and certificate signed by the CA");
  issue->add_option("dir", o->dir, "The keys directory")->required();
  auto* host = issue->add_option("--host", o->host, "A host the program names");
  auto* type = issue->add_option("--robot-type", o->robot_type,
                                 "The open type (`robot *: T`) of a robot that joins...");
  auto* name = issue->add_option("--name", o->name, "...under this name");
  auto* observer = issue->add_option(
      "--observer", o->observer, "A participant that only reads telemetry (canopy sim's monitor)");
  host->excludes(type)->excludes(name)->excludes(observer);
  observer->excludes(type)->excludes(name);
  type->needs(name);
  name->needs(type);
  issue->add_option("--days", o->days, "Validity in days (default 365)")
      ->check(CLI::Range(1, kMaxDays));

  auto* revoke = cmd->add_subcommand("revoke", "Put a host's certificate on the CRL");
  revoke->add_option("dir", o->dir, "The keys directory")->required();
  revoke->add_option("--host", o->host, "The host (or joining robot) to revoke")->required();

  auto* list = cmd->add_subcommand("list", "The certificates issued in DIR");
  list->add_option("dir", o->dir, "The keys directory")->required();

  return [o, init, issue, revoke, list] {
    try {
      if (init->parsed()) {
        security::FleetOptions options;
        options.organization = o->organization;
        options.days = o->ca_days;
        printIdentity(security::initFleet(o->dir, options));
      } else if (issue->parsed()) {
        if (o->host.empty() && o->name.empty() && o->observer.empty()) {
          std::cerr << "canopy: error: keys issue needs --host NAME, --robot-type T --name N or "
                       "--observer NAME\n";
          return 2;
        }
        security::IssueOptions options;
        options.name = !o->host.empty() ? o->host : !o->name.empty() ? o->name : o->observer;
        options.observer = !o->observer.empty();
        options.robot_type = o->robot_type;
        options.valid_for = std::chrono::hours(24) * o->days;
        printIdentity(security::issueHost(o->dir, options));
      } else if (revoke->parsed()) {
        const security::Identity id = security::revokeHost(o->dir, o->host);
        fmt::print("revoked ");
        printIdentity(id);
      } else if (list->parsed()) {
        for (const auto& id : security::listHosts(o->dir)) printIdentity(id);
      }
    } catch (const security::SecurityError& e) {
      std::cerr << "canopy: error: " << e.what() << '\n';
      return 2;
    }
    return 0;
  };
}

}  // namespace canopy::cli

#pragma once
// Where the bench runs (docs/deploy.md): the scenario's `bench.network` (interfaces, discovery)
// and `scvbench run --placement FILE` (which host each service runs on, and how to reach it).
//
//   bench:
//     network:
//       interfaces: [10.0.0.5]      # this host's addresses the participants may use (default 127.0.0.1)
//       peers: [10.0.0.6]           # simple discovery: unicast initial peers (default: the interfaces)
//       discovery: server           # simple (default) | server
//       servers: ["0@10.0.0.1:11811", "1@10.0.0.2:11811"]   # server: primary first, then backups
//
// Placement file:
//   supervisor: ctl                 # the host the supervisor runs on (a key of hosts)
//   hosts:
//     ctl: {address: 10.0.0.4}      # no ssh: the supervisor's own host
//     sim: {address: 10.0.0.1, ssh: root@10.0.0.1, bin_dir: /opt/scv/bin}
//   services: {plant: sim, sensor-emulator: sim, mpc: target, actuator-gateway: rig}
//   ssh_options: [-F, /etc/scvbench/ssh_config]   # for every ssh (a host's own ssh_options follow)
//   work_dir: /tmp/scvbench-remote  # each remote host's staging directory for a run
// A service not listed runs on the supervisor's host. With a placement every participant's
// interface is its host's address, and simple discovery's peers default to every host's address.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "scv/dds/participant.hpp"
#include "scv/hil/scenario.hpp"

namespace scv::supervisor {

struct PlacedHost {
  std::string name;
  std::string address;                   // IPv4: its participants' interface
  std::string ssh;                       // ssh destination; empty: the supervisor's host
  std::vector<std::string> ssh_options;  // the file's, then the host's
  std::string bin_dir;                   // scvbench and scv-* on that host (default: the local bin dir)
  std::string work_dir;                  // parent of the run's staging directory there
  bool remote() const { return !ssh.empty(); }
};

struct Placement {
  std::string file;
  std::string supervisor;                       // host name
  std::map<std::string, PlacedHost> hosts;      // by name
  std::map<std::string, std::string> services;  // service -> host name (every service of the run)
  const PlacedHost& hostOf(const std::string& service) const;
  const PlacedHost& supervisorHost() const { return hosts.at(supervisor); }
  std::vector<std::string> remoteHosts() const;  // hosts with a service, not the supervisor's
};

// Strict: unknown keys, services or hosts, bad addresses -> scv::common::ConfigError (file, key,
// line). `services` are the names a run starts; `local_bin_dir` the default bin_dir.
Placement loadPlacement(const std::string& file, const std::vector<std::string>& services,
                        const std::string& local_bin_dir);

// The scenario's bench.network (ConfigError on bad input); default: loopback.
scv::dds::NetworkConfig readNetwork(const scv::hil::Scenario& s);
// The network of a participant on `host` of `placement` (nullptr: no placement, `base` as is).
scv::dds::NetworkConfig networkOn(const scv::dds::NetworkConfig& base, const Placement* placement,
                                  const std::string& host);

}  // namespace scv::supervisor

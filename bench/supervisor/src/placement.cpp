#include "scv/supervisor/placement.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <set>

#include "scv/common/config.hpp"

namespace scv::supervisor {

const PlacedHost& Placement::hostOf(const std::string& service) const {
  const auto it = services.find(service);
  return hosts.at(it == services.end() ? supervisor : it->second);
}

std::vector<std::string> Placement::remoteHosts() const {
  std::set<std::string> r;
  for (const auto& [svc, host] : services)
    if (hosts.at(host).remote()) r.insert(host);
  return {r.begin(), r.end()};
}

Placement loadPlacement(const std::string& file, const std::vector<std::string>& services,
                        const std::string& local_bin_dir) {
  const YAML::Node root = scv::common::loadYamlFile(file);
  scv::common::ConfigReader r(root, file);
  Placement p;
  p.file = file;
  const std::vector<std::string> common_opts = r.strings("ssh_options", std::vector<std::string>{});
  const std::string work_dir = r.string("work_dir", std::string("/tmp/scvbench-remote"));
  if (work_dir.empty() || work_dir[0] != '/') r.fail("work_dir", "must be an absolute path");
  scv::common::ConfigReader hosts = r.child("hosts");
  if (!hosts.node().IsMap() || hosts.node().size() == 0)
    r.fail("hosts", "missing: a map of host name -> {address, ssh}");
  std::set<std::string> addresses;
  for (const auto& kv : hosts.node()) {
    const std::string name = kv.first.as<std::string>();
    scv::common::ConfigReader h = hosts.child(name);
    PlacedHost ph;
    ph.name = name;
    ph.address = h.string("address");
    if (!scv::dds::isIpv4Address(ph.address)) h.fail("address", "'" + ph.address + "' is not an IPv4 address");
    if (!addresses.insert(ph.address).second) h.fail("address", ph.address + " is the address of another host");
    ph.ssh = h.string("ssh", std::string());
    ph.ssh_options = common_opts;
    for (const auto& o : h.strings("ssh_options", std::vector<std::string>{})) ph.ssh_options.push_back(o);
    ph.bin_dir = h.string("bin_dir", local_bin_dir);
    if (ph.bin_dir.empty() || ph.bin_dir[0] != '/') h.fail("bin_dir", "must be an absolute path");
    ph.work_dir = h.string("work_dir", work_dir);
    if (ph.work_dir.empty() || ph.work_dir[0] != '/') h.fail("work_dir", "must be an absolute path");
    p.hosts[name] = ph;
  }
  std::vector<std::string> names;
  for (const auto& [n, h] : p.hosts) names.push_back(n);
  p.supervisor = r.choice("supervisor", std::nullopt, names);
  if (p.hosts[p.supervisor].remote())
    r.fail("supervisor", "host " + p.supervisor + " has an ssh destination: the supervisor's host is reached locally");
  scv::common::ConfigReader svc = r.child("services");
  for (const auto& kv : svc.node()) {
    const std::string s = kv.first.as<std::string>();
    if (std::find(services.begin(), services.end(), s) == services.end()) {
      std::string list;
      for (const auto& n : services) list += (list.empty() ? "" : ", ") + n;
      svc.fail(s, "unknown service (this run starts: " + list + ")");
    }
    p.services[s] = svc.choice(s, std::nullopt, names);
  }
  for (const auto& s : services)
    if (!p.services.count(s)) p.services[s] = p.supervisor;
  r.rejectUnknown();
  return p;
}

scv::dds::NetworkConfig readNetwork(const scv::hil::Scenario& s) {
  scv::common::ConfigReader bench(s.bench, s.file, "bench");
  scv::common::ConfigReader r = bench.child("network");
  scv::dds::NetworkConfig n;
  n.interfaces = r.strings("interfaces", std::vector<std::string>{});
  for (const auto& a : n.interfaces)
    if (!scv::dds::isIpv4Address(a)) r.fail("interfaces", "'" + a + "' is not an IPv4 address");
  n.peers = r.strings("peers", std::vector<std::string>{});
  for (const auto& a : n.peers)
    if (!scv::dds::isIpv4Address(a)) r.fail("peers", "'" + a + "' is not an IPv4 address");
  const std::string discovery = r.choice("discovery", std::string("simple"), {"simple", "server"});
  const std::vector<std::string> servers = r.strings("servers", std::vector<std::string>{});
  if (discovery == "server") {
    if (servers.empty()) r.fail("servers", "discovery: server needs at least one server, e.g. [\"0@10.0.0.1:11811\"]");
    if (!n.peers.empty()) r.fail("peers", "peers are for discovery: simple (the servers do the discovery)");
    std::set<int> ids;
    for (const auto& t : servers) {
      try {
        n.servers.push_back(scv::dds::parseDiscoveryServer(t));
      } catch (const std::invalid_argument& e) {
        r.fail("servers", e.what());
      }
      if (!ids.insert(n.servers.back().id).second)
        r.fail("servers", "server id " + std::to_string(n.servers.back().id) + " appears twice");
    }
  } else if (!servers.empty()) {
    r.fail("servers", "servers need discovery: server");
  }
  r.rejectUnknown();  // the rest of bench: is readBenchSettings's
  return n;
}

scv::dds::NetworkConfig networkOn(const scv::dds::NetworkConfig& base, const Placement* placement,
                                  const std::string& host) {
  if (!placement) return base;
  scv::dds::NetworkConfig n = base;
  n.interfaces = {placement->hosts.at(host).address};
  if (n.servers.empty() && n.peers.empty()) {
    std::set<std::string> used;  // the hosts the run uses: the supervisor's and the services'
    used.insert(placement->supervisorHost().address);
    for (const auto& [svc, h] : placement->services) used.insert(placement->hosts.at(h).address);
    n.peers.assign(used.begin(), used.end());
  }
  return n;
}

}  // namespace scv::supervisor

// bench.network and the placement file (scv/supervisor/placement.hpp): what they accept, the
// network each participant gets, and the errors (file, key, line) for what they refuse.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "scv/common/config.hpp"
#include "scv/supervisor/placement.hpp"

namespace {
namespace fs = std::filesystem;
using scv::supervisor::loadPlacement;
const std::vector<std::string> kServices = {"plant", "sensor-emulator", "mpc", "actuator-gateway"};

fs::path write(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("scv_placement_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(p) << text;
  return p;
}

const char* kRig =
    "supervisor: ctl\n"
    "ssh_options: [-F, /etc/scv/ssh_config]\n"
    "hosts:\n"
    "  ctl: {address: 10.0.0.4}\n"
    "  sim: {address: 10.0.0.1, ssh: root@10.0.0.1, ssh_options: [-p, '2222'], bin_dir: /opt/scv/bin}\n"
    "  target: {address: 10.0.0.2, ssh: bench@10.0.0.2}\n"
    "services: {plant: sim, mpc: target}\n";

scv::common::ConfigError errorOf(const std::string& text) {
  const fs::path p = write("bad.yaml", text);
  try {
    loadPlacement(p.string(), kServices, "/build/bin");
  } catch (const scv::common::ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted:\n" << text;
  return scv::common::ConfigError("", "", 0, "");
}

TEST(Placement, ServicesOnTheirHostsTheRestOnTheSupervisorsAndSshOptionsInOrder) {
  const auto p = loadPlacement(write("rig.yaml", kRig).string(), kServices, "/build/bin");
  EXPECT_EQ(p.supervisor, "ctl");
  EXPECT_EQ(p.hostOf("plant").name, "sim");
  EXPECT_EQ(p.hostOf("mpc").name, "target");
  EXPECT_EQ(p.hostOf("sensor-emulator").name, "ctl");  // not listed
  EXPECT_FALSE(p.hostOf("actuator-gateway").remote());
  EXPECT_EQ(p.hostOf("plant").bin_dir, "/opt/scv/bin");
  EXPECT_EQ(p.hostOf("mpc").bin_dir, "/build/bin");  // the supervisor's by default
  EXPECT_EQ(p.hostOf("plant").ssh_options, (std::vector<std::string>{"-F", "/etc/scv/ssh_config", "-p", "2222"}));
  EXPECT_EQ(p.hostOf("mpc").work_dir, "/tmp/scvbench-remote");
  EXPECT_EQ(p.remoteHosts(), (std::vector<std::string>{"sim", "target"}));
}

TEST(Placement, EachParticipantUsesItsHostsAddressAndPeersAreTheHostsOfTheRun) {
  const auto p = loadPlacement(write("rig2.yaml", kRig).string(), kServices, "/build/bin");
  const auto n = scv::supervisor::networkOn({}, &p, "target");
  EXPECT_EQ(n.interfaces, (std::vector<std::string>{"10.0.0.2"}));
  EXPECT_EQ(n.peers, (std::vector<std::string>{"10.0.0.1", "10.0.0.2", "10.0.0.4"}));
  EXPECT_TRUE(n.servers.empty());
  // discovery servers: no peers
  scv::dds::NetworkConfig ds;
  ds.servers.push_back(scv::dds::parseDiscoveryServer("1@10.0.0.9:7400"));
  const auto c = scv::supervisor::networkOn(ds, &p, "sim");
  EXPECT_TRUE(c.peers.empty());
  EXPECT_EQ(c.interfaces, (std::vector<std::string>{"10.0.0.1"}));
  // without a placement the scenario's network as it is
  EXPECT_TRUE(scv::supervisor::networkOn({}, nullptr, "").isDefault());
}

TEST(Placement, BadFilesAreRefusedNamingKeyAndLine) {
  auto e = errorOf("supervisor: ctl\nhosts:\n  ctl: {address: 10.0.0.4}\nservices: {plant: ctl, mcp: ctl}\n");
  EXPECT_EQ(e.key, "services.mcp");
  EXPECT_EQ(e.line, 4);
  EXPECT_NE(e.reason.find("unknown service"), std::string::npos) << e.reason;
  e = errorOf("supervisor: ctl\nhosts:\n  ctl: {address: 10.0.0.4}\nservices: {plant: far}\n");
  EXPECT_EQ(e.key, "services.plant");
  e = errorOf("supervisor: ctl\nhosts:\n  ctl: {address: 10.0.0.400}\n");
  EXPECT_EQ(e.key, "hosts.ctl.address");
  EXPECT_EQ(e.line, 3);
  e = errorOf("supervisor: ctl\nhosts:\n  ctl: {address: 10.0.0.4}\n  b: {address: 10.0.0.4, ssh: b}\n");
  EXPECT_EQ(e.key, "hosts.b.address");
  e = errorOf("supervisor: b\nhosts:\n  b: {address: 10.0.0.4, ssh: root@b}\n");
  EXPECT_EQ(e.key, "supervisor");
  e = errorOf("supervisor: ctl\nhosts:\n  ctl: {address: 10.0.0.4, bin_dir: build/bin}\n");
  EXPECT_EQ(e.key, "hosts.ctl.bin_dir");
  e = errorOf("supervisor: ctl\nhosts:\n  ctl: {address: 10.0.0.4}\nport: 22\n");
  EXPECT_EQ(e.key, "port");
  e = errorOf("supervisor: ctl\n");
  EXPECT_EQ(e.key, "hosts");
}

scv::common::ConfigError networkError(const std::vector<std::string>& sets) {
  try {
    scv::supervisor::readNetwork(scv::hil::loadScenario(std::string(SCV_CONFIG_DIR) + "/scenarios/step.yaml", sets));
  } catch (const scv::common::ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted";
  return scv::common::ConfigError("", "", 0, "");
}

TEST(BenchNetwork, DefaultIsLoopbackAndServersAreParsed) {
  const auto s = scv::hil::loadScenario(std::string(SCV_CONFIG_DIR) + "/scenarios/step.yaml");
  EXPECT_TRUE(scv::supervisor::readNetwork(s).isDefault());
  const auto n = scv::supervisor::readNetwork(scv::hil::loadScenario(
      std::string(SCV_CONFIG_DIR) + "/scenarios/step.yaml",
      {"bench.network.discovery=server", "bench.network.servers=[\"0@10.0.0.1:11811\", \"1@10.0.0.2\"]",
       "bench.network.interfaces=[10.0.0.5]"}));
  ASSERT_EQ(n.servers.size(), 2u);
  EXPECT_EQ(n.servers[1].port, 11811);  // the default port
  EXPECT_EQ(n.servers[1].str(), "1@10.0.0.2:11811");
  // the services' command line carries it whole
  const auto back = scv::dds::parseNetworkArgs(n.args());
  EXPECT_EQ(back.args(), n.args());
}

TEST(BenchNetwork, BadSectionsAreRefusedNamingTheKey) {
  EXPECT_EQ(networkError({"bench.network.discovery=server"}).key, "bench.network.servers");
  EXPECT_EQ(networkError({"bench.network.servers=[\"0@10.0.0.1\"]"}).key, "bench.network.servers");
  EXPECT_EQ(networkError({"bench.network.discovery=server", "bench.network.servers=[\"x@10.0.0.1\"]"}).key,
            "bench.network.servers");
  EXPECT_EQ(
      networkError({"bench.network.discovery=server", "bench.network.servers=[\"0@1.2.3.4\", \"0@1.2.3.5\"]"}).key,
      "bench.network.servers");
  EXPECT_EQ(networkError({"bench.network.interfaces=[eth0]"}).key, "bench.network.interfaces");
  EXPECT_EQ(networkError({"bench.network.discovery=multicast"}).key, "bench.network.discovery");
  EXPECT_EQ(networkError({"bench.network.peer=[1.2.3.4]"}).key, "bench.network.peer");
}

TEST(BenchNetwork, DiscoveryServerSpecs) {
  EXPECT_EQ(scv::dds::parseDiscoveryServer("3@192.168.1.7:7412").str(), "3@192.168.1.7:7412");
  for (const char* bad :
       {"@1.2.3.4", "1.2.3.4", "256@1.2.3.4", "1@1.2.3.4:0", "1@1.2.3.4:65536", "1@host", "1@1.2.3.4:x"})
    EXPECT_THROW(scv::dds::parseDiscoveryServer(bad), std::invalid_argument) << bad;
  EXPECT_THROW(scv::dds::parseNetworkArgs({"--interface", "eth0"}), std::invalid_argument);
  EXPECT_THROW(scv::dds::parseNetworkArgs({"--peer"}), std::invalid_argument);
}

}  // namespace

#include "scv/dds/participant.hpp"

#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/log/Log.hpp>

#include <arpa/inet.h>

#include <cstdlib>
#include <filesystem>
#include <set>

#ifndef SCV_DEFAULT_QOS_FILE
#define SCV_DEFAULT_QOS_FILE "config/qos/scv_bench_qos.xml"
#endif

namespace scv::dds {
using namespace eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

std::string defaultQosFile() {
  if (const char* env = std::getenv("SCV_QOS_FILE"); env && *env) return env;
  return SCV_DEFAULT_QOS_FILE;
}

std::string DiscoveryServer::str() const { return std::to_string(id) + "@" + address + ":" + std::to_string(port); }

std::vector<std::string> NetworkConfig::args() const {
  std::vector<std::string> a;
  for (const auto& i : interfaces) a.insert(a.end(), {"--interface", i});
  for (const auto& p : peers) a.insert(a.end(), {"--peer", p});
  for (const auto& s : servers) a.insert(a.end(), {"--discovery-server", s.str()});
  return a;
}

NetworkConfig parseNetworkArgs(const std::vector<std::string>& args) {
  NetworkConfig n;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& opt = args[i];
    if (i + 1 >= args.size()) throw std::invalid_argument(opt + " needs a value");
    const std::string& v = args[++i];
    if (opt == "--interface" || opt == "--peer") {
      if (!isIpv4Address(v)) throw std::invalid_argument(opt + " must be an IPv4 address, got '" + v + "'");
      (opt == "--interface" ? n.interfaces : n.peers).push_back(v);
    } else if (opt == "--discovery-server") {
      n.servers.push_back(parseDiscoveryServer(v));
    } else {
      throw std::invalid_argument("unknown network option '" + opt + "'");
    }
  }
  return n;
}

bool isIpv4Address(const std::string& s) {
  in_addr a{};
  return !s.empty() && s.size() <= 15 && ::inet_pton(AF_INET, s.c_str(), &a) == 1;
}

DiscoveryServer parseDiscoveryServer(const std::string& s) {
  const auto bad = [&](const std::string& why) {
    return std::invalid_argument("discovery server '" + s + "': " + why + " (expected ID@ADDRESS[:PORT])");
  };
  const size_t at = s.find('@');
  if (at == std::string::npos || at == 0) throw bad("no server id");
  DiscoveryServer d;
  const std::string id = s.substr(0, at);
  if (id.size() > 3 || id.find_first_not_of("0123456789") != std::string::npos) throw bad("id must be 0..255");
  d.id = std::stoi(id);
  if (d.id > 255) throw bad("id must be 0..255");
  std::string rest = s.substr(at + 1);
  if (const size_t colon = rest.find(':'); colon != std::string::npos) {
    const std::string port = rest.substr(colon + 1);
    if (port.empty() || port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos)
      throw bad("port must be 1..65535");
    d.port = std::stoi(port);
    if (d.port < 1 || d.port > 65535) throw bad("port must be 1..65535");
    rest = rest.substr(0, colon);
  }
  if (!isIpv4Address(rest)) throw bad("'" + rest + "' is not an IPv4 address");
  d.address = rest;
  return d;
}

namespace {
using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;

Locator_t udpLocator(const std::string& address, uint32_t port) {
  Locator_t l;
  l.kind = LOCATOR_KIND_UDPv4;
  IPLocator::setIPv4(l, address);
  l.port = port;  // 0: the well-known ports of the domain (per participant id for initial peers)
  return l;
}

// The profile's participant QoS with its transport and discovery replaced: one UDPv4 transport on
// the allow-listed interfaces (the profile's shared-memory and data-sharing stay off), unicast
// locators on those addresses, and either unicast initial peers or discovery-server clients.
void applyNetwork(DomainParticipantQos& qos, const NetworkConfig& net) {
  const std::vector<std::string> ifaces =
      net.interfaces.empty() ? std::vector<std::string>{"127.0.0.1"} : net.interfaces;
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList = ifaces;
  udp->maxInitialPeersRange = 12;  // as the profile: the supervisor, 4 services, spare participants
  qos.transport().use_builtin_transports = false;
  qos.transport().user_transports.clear();
  qos.transport().user_transports.push_back(udp);
  auto& wire = qos.wire_protocol();
  auto& b = wire.builtin;
  b.metatrafficUnicastLocatorList.clear();
  wire.default_unicast_locator_list.clear();
  for (const auto& a : ifaces) {
    b.metatrafficUnicastLocatorList.push_back(udpLocator(a, 0));
    wire.default_unicast_locator_list.push_back(udpLocator(a, 0));
  }
  b.initialPeersList.clear();
  if (net.servers.empty()) {
    for (const auto& p : net.peers.empty() ? ifaces : net.peers) b.initialPeersList.push_back(udpLocator(p, 0));
    return;
  }
  auto& disc = b.discovery_config;
  disc.discoveryProtocol = eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT;
  disc.m_DiscoveryServers.clear();
  for (const auto& s : net.servers) {
    eprosima::fastrtps::rtps::RemoteServerAttributes r;
    eprosima::fastrtps::rtps::get_server_client_default_guidPrefix(s.id, r.guidPrefix);
    r.metatrafficUnicastLocatorList.push_back(udpLocator(s.address, static_cast<uint32_t>(s.port)));
    disc.m_DiscoveryServers.push_back(r);
  }
  // a client pings its servers at this period until they answer: start-up waits on it
  disc.discoveryServer_client_syncperiod = eprosima::fastrtps::Duration_t(0, 100000000);
}

// DDS Security's builtin plugins on the keystore's files (file:// URIs of absolute paths: Fast DDS
// strips the scheme and opens the rest).
void applySecurity(DomainParticipantQos& qos, const SecurityConfig& sec) {
  const auto uri = [](const std::string& f) {
    return "file://" + std::filesystem::absolute(f).lexically_normal().string();
  };
  auto& props = qos.properties().properties();
  const std::string auth = "dds.sec.auth.builtin.PKI-DH.";
  const std::string access = "dds.sec.access.builtin.Access-Permissions.";
  props.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  props.emplace_back(auth + "identity_ca", uri(sec.caFile()));
  props.emplace_back(auth + "identity_certificate", uri(sec.certificateFile()));
  props.emplace_back(auth + "private_key", uri(sec.keyFile()));
  props.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  props.emplace_back(access + "permissions_ca", uri(sec.caFile()));
  props.emplace_back(access + "governance", uri(sec.governanceFile()));
  props.emplace_back(access + "permissions", uri(sec.permissionsFile()));
  props.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

// Profiles are registered process-wide by the factory; load each file once.
void loadProfilesOnce(const std::string& file) {
  static std::mutex m;
  static std::set<std::string> loaded;
  std::lock_guard lk(m);
  if (loaded.count(file)) return;
  if (DomainParticipantFactory::get_instance()->load_XML_profiles_file(file) != ReturnCode_t::RETCODE_OK)
    throw DdsError("cannot load DDS QoS profiles from " + file);
  loaded.insert(file);
}
}  // namespace

Participant::Participant(int domain, std::string source, const std::string& qos_file, const NetworkConfig& network,
                         const SecurityConfig& security)
    : domain_(domain), source_(std::move(source)), security_identity_(security.enabled() ? security.identity : "") {
  if (domain < 0 || domain > 232) throw DdsError("DDS domain id must be in 0..232, got " + std::to_string(domain));
  // Fast DDS logs warnings to stdout (e.g. about ports of other participants); keep service logs readable.
  Log::SetVerbosity(Log::Kind::Error);
  loadProfilesOnce(qos_file);
  auto* factory = DomainParticipantFactory::get_instance();
  if (network.isDefault() && !security.enabled()) {
    participant_ = factory->create_participant_with_profile(domain, profiles::kParticipant);
  } else {
    DomainParticipantQos qos;
    if (factory->get_participant_qos_from_profile(profiles::kParticipant, qos) != ReturnCode_t::RETCODE_OK)
      throw DdsError(std::string("no participant profile ") + profiles::kParticipant + " in " + qos_file);
    if (!network.isDefault()) applyNetwork(qos, network);
    if (security.enabled()) applySecurity(qos, security);
    participant_ = factory->create_participant(domain, qos);
  }
  if (!participant_) {
    if (security.enabled())  // the plugins' own reason is in the log (Fast DDS logs errors)
      throw DdsError("cannot create DDS participant on domain " + std::to_string(domain) + " as identity '" +
                     security.identity + "' of " + security.dir +
                     ": DDS Security refused its certificate, key, governance or permissions");
    throw DdsError("cannot create DDS participant on domain " + std::to_string(domain));
  }
  publisher_ = participant_->create_publisher(PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
  if (!publisher_ || !subscriber_) throw DdsError("cannot create DDS publisher/subscriber");
}

Participant::~Participant() {
  if (!participant_) return;
  participant_->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

Topic* Participant::topicFor(const char* name, const std::function<TopicDataType*()>& make) {
  std::lock_guard lk(topics_mutex_);
  if (auto it = topics_.find(name); it != topics_.end()) return it->second;
  TypeSupport type(make());
  if (TypeSupport known = participant_->find_type(type.get_type_name()); known)
    type = known;  // a second topic of a type (TopicMark)
  else if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK)
    throw DdsError(std::string("cannot register DDS type for ") + name);
  Topic* t = participant_->create_topic(name, type.get_type_name(), TOPIC_QOS_DEFAULT);
  if (!t) throw DdsError(std::string("cannot create DDS topic ") + name);
  topics_[name] = t;
  return t;
}

}  // namespace scv::dds

// scvbench discovery-server: a Fast DDS Discovery Server for a bench whose scenario says
// `bench.network.discovery: server` (docs/deploy.md). It is eProsima's own server (Debian's
// fastdds-tools, `fast-discovery-server`), exec'd with an XML profile that gives it the bench's
// transport: UDPv4 on its one address only, no shared memory. Without that profile the server
// also listens on every other interface and answers a client on its own host through loopback,
// where the bench's participants (allow-listed to their address) never hear it. A systemd unit
// (deploy/systemd/scv-discovery-server@.service) and the tests start this same command.
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>

#include "command.hpp"
#include "scv/dds/participant.hpp"

namespace {

int discoveryServerCommand(const std::vector<std::string>& args) {
  const auto usage = [](std::ostream& os) {
    os << "usage: scvbench discovery-server ID@ADDRESS[:PORT]   (e.g. 0@10.0.0.1:11811)\n"
          "  runs fast-discovery-server (Debian package fastdds-tools) as server ID on ADDRESS:PORT;\n"
          "  the bench's participants are its clients when bench.network.servers lists it\n";
  };
  if (args.size() == 1 && (args[0] == "--help" || args[0] == "-h")) {
    usage(std::cout);
    return scv::cli::kExitOk;
  }
  if (args.size() != 1) {
    usage(std::cerr);
    return scv::cli::kExitBadInput;
  }
  scv::dds::DiscoveryServer s;
  try {
    s = scv::dds::parseDiscoveryServer(args[0]);
  } catch (const std::invalid_argument& e) {
    std::cerr << "scvbench discovery-server: " << e.what() << "\n";
    return scv::cli::kExitBadInput;
  }
  // the profile, in a directory of the user's alone
  const char* runtime = std::getenv("XDG_RUNTIME_DIR");
  const std::string dir =
      (runtime && *runtime ? std::string(runtime) : "/tmp") + "/scvbench-discovery-" + std::to_string(::getuid());
  struct stat st {};
  if (::mkdir(dir.c_str(), 0700) != 0 && errno != EEXIST) {
    std::cerr << "scvbench discovery-server: cannot create " << dir << ": " << std::strerror(errno) << "\n";
    return scv::cli::kExitFailed;
  }
  if (::lstat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode) || st.st_uid != ::getuid() || (st.st_mode & 077)) {
    std::cerr << "scvbench discovery-server: " << dir << " is not a directory of yours alone (mode 0700)\n";
    return scv::cli::kExitFailed;
  }
  const std::string xml =
      dir + "/server-" + std::to_string(s.id) + "-" + s.address + "-" + std::to_string(s.port) + ".xml";
  char prefix[8];
  std::snprintf(prefix, sizeof prefix, "%02x", s.id);  // byte 2 of the well-known server prefix
  {
    std::ofstream f(xml, std::ios::trunc);
    f << "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n"
         "<dds xmlns=\"http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles\">\n<profiles>\n"
         "  <transport_descriptors><transport_descriptor>\n"
         "    <transport_id>scv_discovery_udp</transport_id><type>UDPv4</type>\n"
         "    <interfaceWhiteList><address>"
      << s.address
      << "</address></interfaceWhiteList>\n"
         "  </transport_descriptor></transport_descriptors>\n"
         "  <participant profile_name=\"scv_discovery_server\" is_default_profile=\"true\"><rtps>\n"
         "    <prefix>44.53."
      << prefix
      << ".5f.45.50.52.4f.53.49.4d.41</prefix>\n"
         "    <useBuiltinTransports>false</useBuiltinTransports>\n"
         "    <userTransports><transport_id>scv_discovery_udp</transport_id></userTransports>\n"
         "    <builtin><discovery_config><discoveryProtocol>SERVER</discoveryProtocol></discovery_config>\n"
         "      <metatrafficUnicastLocatorList><locator><udpv4><address>"
      << s.address << "</address><port>" << s.port
      << "</port></udpv4></locator></metatrafficUnicastLocatorList>\n"
         "    </builtin>\n  </rtps></participant>\n</profiles>\n</dds>\n";
    if (!f) {
      std::cerr << "scvbench discovery-server: cannot write " << xml << "\n";
      return scv::cli::kExitFailed;
    }
  }
  std::cerr << "scvbench discovery-server: server " << s.str() << " (profile " << xml << ")\n" << std::flush;
  ::execlp("fast-discovery-server", "fast-discovery-server", "-x", xml.c_str(), static_cast<char*>(nullptr));
  std::cerr << "scvbench discovery-server: cannot run fast-discovery-server: " << std::strerror(errno)
            << " (install Debian's fastdds-tools)\n";
  return scv::cli::kExitFailed;
}

}  // namespace

SCV_REGISTER_COMMAND("discovery-server", "runs a Fast DDS Discovery Server for bench.network.servers",
                     &discoveryServerCommand);

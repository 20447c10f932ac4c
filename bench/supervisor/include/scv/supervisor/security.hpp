#pragma once
// DDS Security of the bench (docs/security.md): the keystore `scvbench security init DIR` writes
// (a bench CA, the signed governance, per identity a key, a certificate and signed permissions),
// the check of a keystore before anything starts, and the scenario's `bench.security`.
//
//   bench:
//     security: {dir: DIR}    # every participant of the bench authenticates with its identity of DIR
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "scv/hil/scenario.hpp"

namespace scv::supervisor {

// The identities of a keystore: the four services (each its name), the supervisor (`run`, `up`)
// and the operator (`inject`, `clear`). The fin servo is on the CAN bus, not on DDS: it has none.
inline constexpr const char* kOperatorIdentity = "operator";
inline constexpr const char* kSupervisorIdentity = "supervisor";
std::vector<std::string> securityIdentities();

// What an identity's permissions allow: the DDS topics it may publish and subscribe.
struct TopicGrants {
  std::vector<std::string> publish;
  std::vector<std::string> subscribe;
};
// Throws std::out_of_range for an unknown identity.
TopicGrants grantsOf(const std::string& identity);

// A keystore file that cannot be used: missing, unreadable, not PEM/S-MIME, expired or not yet
// valid, issued or signed by another CA, tampered after signing, a key that is not the
// certificate's. `file` names it.
class SecurityError : public std::runtime_error {
 public:
  SecurityError(std::string file, const std::string& reason);
  std::string file;
};

// Writes a new keystore into `dir` (created mode 0700; it must not exist or be empty):
// certificates valid from now for `valid_days` days. Throws SecurityError (naming the file) or
// std::invalid_argument (dir not empty, valid_days < 1).
void initKeystore(const std::filesystem::path& dir, int valid_days);

// Checks what Fast DDS will check, before any participant is made, for each of `identities`: the
// CA, the governance and the identity's certificate, key and permissions are readable, within
// their validity, issued/signed by the keystore's CA and unmodified since. Throws SecurityError
// for the first bad file.
void checkKeystore(const std::filesystem::path& dir, const std::vector<std::string>& identities);

// The files a participant of `identities` reads, relative to the keystore (what a placed run
// copies to a host: never the CA's key nor another identity's files).
std::vector<std::string> keystoreFilesFor(const std::vector<std::string>& identities);

// The scenario's bench.security.dir as an absolute path, "" when absent (ConfigError on bad input:
// unknown keys, an empty dir, discovery through servers, which would need identities of their own).
std::string readSecurityDir(const scv::hil::Scenario& s);

}  // namespace scv::supervisor

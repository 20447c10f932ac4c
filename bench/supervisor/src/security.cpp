#include "scv/supervisor/security.hpp"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/rand.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <memory>

#include "scv/common/config.hpp"
#include "scv/dds/participant.hpp"
#include "scv/dds/topics.hpp"
#include "scv/supervisor/bench_map.hpp"

namespace fs = std::filesystem;

namespace scv::supervisor {
using namespace scv::dds;

namespace {

// Every domain id a bench may take (scvbench run --domain, bench.domain: 0..232).
constexpr int kMinDomain = 0;
constexpr int kMaxDomain = 232;

template <class T, void (*F)(T*)>
struct Deleter {
  void operator()(T* p) const { F(p); }
};
using X509Ptr = std::unique_ptr<X509, Deleter<X509, X509_free>>;
using KeyPtr = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY, EVP_PKEY_free>>;
using BioPtr = std::unique_ptr<BIO, Deleter<BIO, BIO_free_all>>;
using StorePtr = std::unique_ptr<X509_STORE, Deleter<X509_STORE, X509_STORE_free>>;
using StoreCtxPtr = std::unique_ptr<X509_STORE_CTX, Deleter<X509_STORE_CTX, X509_STORE_CTX_free>>;
using Pkcs7Ptr = std::unique_ptr<PKCS7, Deleter<PKCS7, PKCS7_free>>;

// The OpenSSL error queue's oldest reason ("" if empty), the queue cleared.
std::string sslError() {
  const unsigned long e = ERR_get_error();
  ERR_clear_error();
  if (!e) return "";
  char buf[256];
  ERR_error_string_n(e, buf, sizeof buf);
  return buf;
}

std::string dataTopic(const std::string& target) {
  if (target == topic::kTruth) return TopicTraits<PlantTruth>::kName;
  if (target == topic::kSensor) return TopicTraits<SensorSample>::kName;
  if (target == topic::kCommand) return TopicTraits<ControlCommand>::kName;
  if (target == topic::kActuator) return TopicTraits<ActuatorState>::kName;
  throw std::out_of_range("no data topic '" + target + "'");
}

// ---- files ----

BioPtr openRead(const fs::path& p) {
  // readable at all, with the system's reason when not (BIO_new_file's would be OpenSSL's)
  if (FILE* f = std::fopen(p.c_str(), "rb"))
    std::fclose(f);
  else
    throw SecurityError(p.string(), std::string("cannot read: ") + std::strerror(errno));
  BioPtr b(BIO_new_file(p.c_str(), "rb"));
  if (!b) throw SecurityError(p.string(), "cannot read: " + sslError());
  return b;
}

void writeFile(const fs::path& p, const std::string& text, mode_t mode) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f << text;
  f.close();
  if (!f) throw SecurityError(p.string(), std::string("cannot write: ") + std::strerror(errno));
  if (::chmod(p.c_str(), mode) != 0)
    throw SecurityError(p.string(), std::string("cannot chmod: ") + std::strerror(errno));
}

std::string bioText(BIO* b) {
  BUF_MEM* m = nullptr;
  BIO_get_mem_ptr(b, &m);
  return m ? std::string(m->data, m->length) : std::string();
}

X509Ptr readCert(const fs::path& p) {
  BioPtr b = openRead(p);
  X509Ptr c(PEM_read_bio_X509(b.get(), nullptr, nullptr, nullptr));
  if (!c) throw SecurityError(p.string(), "not a PEM certificate (" + sslError() + ")");
  return c;
}

KeyPtr readKey(const fs::path& p) {
  BioPtr b = openRead(p);
  KeyPtr k(PEM_read_bio_PrivateKey(b.get(), nullptr, nullptr, nullptr));
  if (!k) throw SecurityError(p.string(), "not a PEM private key without passphrase (" + sslError() + ")");
  return k;
}

std::string subjectOf(X509* c) {
  BioPtr b(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(b.get(), X509_get_subject_name(c), 0, XN_FLAG_RFC2253);
  return bioText(b.get());
}

// ---- generation ----

KeyPtr newKey() {
  // ECDSA P-256: one of the two key types PKI-DH accepts (with RSA-2048), and the cheaper handshake
  KeyPtr k(EVP_EC_gen("P-256"));
  if (!k) throw SecurityError("", "cannot generate an EC P-256 key: " + sslError());
  return k;
}

void addExt(X509* cert, X509* issuer, int nid, const char* value) {
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, issuer, cert, nullptr, nullptr, 0);
  X509_EXTENSION* e = X509V3_EXT_conf_nid(nullptr, &ctx, nid, value);
  if (!e || !X509_add_ext(cert, e, -1)) throw SecurityError("", "cannot add a certificate extension: " + sslError());
  X509_EXTENSION_free(e);
}

// A certificate for `cn` with `key`'s public half, signed by issuer_key (self-signed when issuer is null).
X509Ptr newCert(const std::string& cn, EVP_PKEY* key, X509* issuer, EVP_PKEY* issuer_key, int valid_days, bool ca) {
  X509Ptr c(X509_new());
  X509_set_version(c.get(), 2);
  unsigned char serial[16];
  RAND_bytes(serial, sizeof serial);
  serial[0] &= 0x7f;  // positive
  BIGNUM* bn = BN_bin2bn(serial, sizeof serial, nullptr);
  BN_to_ASN1_INTEGER(bn, X509_get_serialNumber(c.get()));
  BN_free(bn);
  X509_gmtime_adj(X509_getm_notBefore(c.get()), 0);
  X509_time_adj_ex(X509_getm_notAfter(c.get()), valid_days, 0, nullptr);
  X509_NAME* name = X509_get_subject_name(c.get());
  X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_ASC, reinterpret_cast<const unsigned char*>(cn.c_str()), -1, -1, 0);
  X509_set_issuer_name(c.get(), issuer ? X509_get_subject_name(issuer) : name);
  X509_set_pubkey(c.get(), key);
  X509* iss = issuer ? issuer : c.get();
  if (ca) {
    addExt(c.get(), iss, NID_basic_constraints, "critical,CA:TRUE");
    // digitalSignature: the CA also signs the governance and permissions (S/MIME signer)
    addExt(c.get(), iss, NID_key_usage, "critical,digitalSignature,keyCertSign,cRLSign");
  } else {
    addExt(c.get(), iss, NID_basic_constraints, "critical,CA:FALSE");
    addExt(c.get(), iss, NID_key_usage, "critical,digitalSignature,keyAgreement");
  }
  addExt(c.get(), iss, NID_subject_key_identifier, "hash");
  if (!X509_sign(c.get(), issuer_key, EVP_sha256()))
    throw SecurityError("", "cannot sign a certificate: " + sslError());
  return c;
}

std::string pemOf(X509* c) {
  BioPtr b(BIO_new(BIO_s_mem()));
  PEM_write_bio_X509(b.get(), c);
  return bioText(b.get());
}
std::string pemOf(EVP_PKEY* k) {
  BioPtr b(BIO_new(BIO_s_mem()));
  PEM_write_bio_PrivateKey(b.get(), k, nullptr, nullptr, 0, nullptr, nullptr);
  return bioText(b.get());
}

// `text` signed by the CA as the DDS Security spec has it (as `openssl smime -sign -text`): an
// S/MIME multipart/signed message, the document in clear text, the CA's certificate in the signature.
std::string smimeSign(const std::string& text, X509* ca, EVP_PKEY* ca_key) {
  const int flags = PKCS7_DETACHED | PKCS7_TEXT | PKCS7_STREAM;
  BioPtr in(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  Pkcs7Ptr p7(PKCS7_sign(ca, ca_key, nullptr, in.get(), flags));
  if (!p7) throw SecurityError("", "cannot sign: " + sslError());
  BioPtr out(BIO_new(BIO_s_mem()));
  if (!SMIME_write_PKCS7(out.get(), p7.get(), in.get(), flags))
    throw SecurityError("", "cannot write S/MIME: " + sslError());
  return bioText(out.get());
}

std::string isoTime(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

std::string domainsXml(const std::string& indent) {
  return indent + "<domains><id_range><min>" + std::to_string(kMinDomain) + "</min><max>" + std::to_string(kMaxDomain) +
         "</max></id_range></domains>\n";
}

// Authentication required, every topic's discovery, liveliness and data encrypted, every
// submessage signed (the RTPS messages), read and write access controlled by the permissions.
std::string governanceXml() {
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
         "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/"
         "omg_shared_ca_governance.xsd\">\n"
         "  <domain_access_rules>\n"
         "    <domain_rule>\n" +
         domainsXml("      ") +
         "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
         "      <enable_join_access_control>true</enable_join_access_control>\n"
         "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
         "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
         "      <rtps_protection_kind>SIGN</rtps_protection_kind>\n"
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
         "</dds>\n";
}

std::string topicsXml(const std::string& tag, const std::vector<std::string>& topics) {
  if (topics.empty()) return "";
  std::string x = "        <" + tag + ">\n          <topics>\n";
  for (const auto& t : topics) x += "            <topic>" + t + "</topic>\n";
  return x + "          </topics>\n        </" + tag + ">\n";
}

std::string permissionsXml(const std::string& identity, const std::string& subject, std::time_t from, std::time_t to) {
  const TopicGrants g = grantsOf(identity);
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
         "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/"
         "omg_shared_ca_permissions.xsd\">\n"
         "  <permissions>\n"
         "    <grant name=\"" +
         identity +
         "\">\n"
         "      <subject_name>" +
         subject +
         "</subject_name>\n"
         "      <validity>\n"
         "        <not_before>" +
         isoTime(from) +
         "</not_before>\n"
         "        <not_after>" +
         isoTime(to) +
         "</not_after>\n"
         "      </validity>\n"
         "      <allow_rule>\n" +
         domainsXml("        ") + topicsXml("publish", g.publish) + topicsXml("subscribe", g.subscribe) +
         "      </allow_rule>\n"
         "      <default>DENY</default>\n"
         "    </grant>\n"
         "  </permissions>\n"
         "</dds>\n";
}

// ---- checks ----

void checkDates(const fs::path& p, X509* c) {
  if (X509_cmp_current_time(X509_get0_notBefore(c)) > 0) throw SecurityError(p.string(), "certificate not yet valid");
  if (X509_cmp_current_time(X509_get0_notAfter(c)) < 0) throw SecurityError(p.string(), "certificate has expired");
}

// The document of a signed file, verified against the CA (as Fast DDS's Access-Permissions does).
std::string verifiedDocument(const fs::path& p, X509_STORE* store, const fs::path& ca_file) {
  BioPtr in = openRead(p);
  BIO* data = nullptr;
  Pkcs7Ptr p7(SMIME_read_PKCS7(in.get(), &data));
  BioPtr data_owner(data);
  if (!p7) throw SecurityError(p.string(), "not an S/MIME signed document (" + sslError() + ")");
  BioPtr out(BIO_new(BIO_s_mem()));
  if (!PKCS7_verify(p7.get(), nullptr, store, data, out.get(), PKCS7_TEXT))
    throw SecurityError(p.string(), "signature does not verify against " + ca_file.string() +
                                        " (changed after signing, or signed by another CA: " + sslError() + ")");
  return bioText(out.get());
}

std::time_t parseIso(const std::string& s) {
  std::tm tm{};
  const char* end = strptime(s.c_str(), "%Y-%m-%dT%H:%M:%S", &tm);
  if (!end) return -1;
  return timegm(&tm);
}

std::string between(const std::string& doc, const std::string& tag) {
  const std::string open = "<" + tag + ">", close = "</" + tag + ">";
  const size_t a = doc.find(open);
  if (a == std::string::npos) return "";
  const size_t b = doc.find(close, a);
  if (b == std::string::npos) return "";
  return doc.substr(a + open.size(), b - a - open.size());
}

}  // namespace

SecurityError::SecurityError(std::string f, const std::string& reason)
    : std::runtime_error(f.empty() ? reason : f + ": " + reason), file(std::move(f)) {}

std::vector<std::string> securityIdentities() {
  std::vector<std::string> ids(std::begin(scv::hil::kServiceNames), std::end(scv::hil::kServiceNames));
  ids.emplace_back(kSupervisorIdentity);
  ids.emplace_back(kOperatorIdentity);
  return ids;
}

TopicGrants grantsOf(const std::string& identity) {
  TopicGrants g;
  if (identity == kOperatorIdentity) {
    g.publish = {TopicTraits<FaultCommand>::kName};  // inject, clear: nothing else
    // what the live view (the dashboard, as the operator) shows: the four data topics, the
    // services' heartbeats and the bench's events; never the marks, acks or clock it has no use for
    for (const char* t : kDataTopics) g.subscribe.push_back(dataTopic(t));
    g.subscribe.emplace_back(TopicTraits<ServiceStatus>::kName);
    g.subscribe.emplace_back(TopicTraits<BenchEvent>::kName);
    return g;
  }
  if (identity == kSupervisorIdentity) {
    g.publish = {TopicTraits<BenchClock>::kName, TopicTraits<BenchEvent>::kName};
    // lockstep: the marks of a service killed by a process fault, on its behalf (never the
    // plant's: a lockstep kill of the plant is refused)
    for (const char* t : kDataTopics)
      if (std::string(t) != topic::kTruth) g.publish.push_back(topicMarkName(t));
    // the recorder reads every topic
    for (const char* t : kDataTopics) {
      g.subscribe.push_back(dataTopic(t));
      g.subscribe.push_back(topicMarkName(t));
    }
    for (const char* t :
         {TopicTraits<BenchClock>::kName, TopicTraits<TickAck>::kName, TopicTraits<ServiceStatus>::kName,
          TopicTraits<BenchEvent>::kName, TopicTraits<FaultCommand>::kName})
      g.subscribe.emplace_back(t);
    return g;
  }
  const ServiceWiring& w = wiringOf(identity);  // throws std::out_of_range for anything else
  // its data topic and its marks; the lockstep acks, heartbeats and detections (bench events)
  g.publish = {dataTopic(w.publishes), topicMarkName(w.publishes), TopicTraits<TickAck>::kName,
               TopicTraits<ServiceStatus>::kName, TopicTraits<BenchEvent>::kName};
  // its input and its marks, the clock, the live fault commands
  g.subscribe = {dataTopic(w.reads), topicMarkName(w.reads), TopicTraits<BenchClock>::kName,
                 TopicTraits<FaultCommand>::kName};
  return g;
}

void initKeystore(const fs::path& dir, int valid_days) {
  if (valid_days < 1) throw std::invalid_argument("--valid-days must be >= 1, got " + std::to_string(valid_days));
  std::error_code ec;
  if (fs::exists(dir, ec) && !(fs::is_directory(dir, ec) && fs::is_empty(dir, ec)))
    throw std::invalid_argument(dir.string() +
                                " exists and is not an empty directory (a keystore is never overwritten)");
  fs::create_directories(dir, ec);
  if (ec) throw SecurityError(dir.string(), "cannot create: " + ec.message());
  ::chmod(dir.c_str(), 0700);
  const SecurityConfig layout{dir.string(), ""};

  KeyPtr ca_key = newKey();
  X509Ptr ca = newCert("supercav-bench CA", ca_key.get(), nullptr, ca_key.get(), valid_days, true);
  writeFile(dir / "ca.key", pemOf(ca_key.get()), 0600);
  writeFile(layout.caFile(), pemOf(ca.get()), 0644);
  const std::string gov = governanceXml();
  writeFile(dir / "governance.xml", gov, 0644);
  writeFile(layout.governanceFile(), smimeSign(gov, ca.get(), ca_key.get()), 0644);

  const std::time_t now = std::time(nullptr);
  for (const auto& id : securityIdentities()) {
    const SecurityConfig s{dir.string(), id};
    fs::create_directories(s.identityDir(), ec);
    if (ec) throw SecurityError(s.identityDir(), "cannot create: " + ec.message());
    ::chmod(s.identityDir().c_str(), 0700);
    KeyPtr key = newKey();
    X509Ptr cert = newCert(id, key.get(), ca.get(), ca_key.get(), valid_days, false);
    writeFile(s.keyFile(), pemOf(key.get()), 0600);
    writeFile(s.certificateFile(), pemOf(cert.get()), 0644);
    const std::string perm =
        permissionsXml(id, subjectOf(cert.get()), now, now + static_cast<std::time_t>(valid_days) * 86400);
    writeFile(s.identityDir() + "/permissions.xml", perm, 0644);
    writeFile(s.permissionsFile(), smimeSign(perm, ca.get(), ca_key.get()), 0644);
  }
}

void checkKeystore(const fs::path& dir, const std::vector<std::string>& identities) {
  const SecurityConfig layout{dir.string(), ""};
  const fs::path ca_file = layout.caFile();
  X509Ptr ca = readCert(ca_file);
  checkDates(ca_file, ca.get());
  {
    KeyPtr pub(X509_get_pubkey(ca.get()));
    if (!pub || X509_verify(ca.get(), pub.get()) != 1 ||
        X509_NAME_cmp(X509_get_subject_name(ca.get()), X509_get_issuer_name(ca.get())) != 0)
      throw SecurityError(ca_file.string(), "not a self-signed CA certificate");
  }
  StorePtr store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), ca.get());
  verifiedDocument(layout.governanceFile(), store.get(), ca_file);
  for (const auto& id : identities) {
    const SecurityConfig s{dir.string(), id};
    X509Ptr cert = readCert(s.certificateFile());
    StoreCtxPtr ctx(X509_STORE_CTX_new());
    X509_STORE_CTX_init(ctx.get(), store.get(), cert.get(), nullptr);
    if (X509_verify_cert(ctx.get()) != 1) {
      const int err = X509_STORE_CTX_get_error(ctx.get());
      std::string why = X509_verify_cert_error_string(err);
      if (err == X509_V_ERR_UNABLE_TO_GET_ISSUER_CERT_LOCALLY || err == X509_V_ERR_CERT_SIGNATURE_FAILURE)
        why += " (not issued by the CA of " + ca_file.string() + ")";
      ERR_clear_error();
      throw SecurityError(s.certificateFile(), why);
    }
    KeyPtr key = readKey(s.keyFile());
    if (X509_check_private_key(cert.get(), key.get()) != 1) {
      ERR_clear_error();
      throw SecurityError(s.keyFile(), "not the private key of " + s.certificateFile());
    }
    const std::string doc = verifiedDocument(s.permissionsFile(), store.get(), ca_file);
    const std::string subject = subjectOf(cert.get());
    if (between(doc, "subject_name") != subject)
      throw SecurityError(s.permissionsFile(),
                          "grants no permission to " + subject + " (the subject of " + s.certificateFile() + ")");
    const std::time_t from = parseIso(between(doc, "not_before")), to = parseIso(between(doc, "not_after"));
    const std::time_t now = std::time(nullptr);
    if (from < 0 || to < 0) throw SecurityError(s.permissionsFile(), "no validity (not_before, not_after)");
    if (now < from) throw SecurityError(s.permissionsFile(), "permissions not yet valid (from " + isoTime(from) + ")");
    if (now > to) throw SecurityError(s.permissionsFile(), "permissions have expired (" + isoTime(to) + ")");
  }
}

std::vector<std::string> keystoreFilesFor(const std::vector<std::string>& identities) {
  std::vector<std::string> f = {"ca.pem", "governance.p7s"};
  for (const auto& id : identities)
    for (const char* leaf : {"cert.pem", "key.pem", "permissions.p7s"}) f.push_back("identities/" + id + "/" + leaf);
  return f;
}

std::string readSecurityDir(const scv::hil::Scenario& s) {
  scv::common::ConfigReader bench(s.bench, s.file, "bench");
  if (!bench.has("security")) return "";
  scv::common::ConfigReader r = bench.child("security");
  const std::string dir = r.string("dir");
  if (dir.empty()) r.fail("dir", "must name the keystore directory (scvbench security init DIR)");
  r.rejectUnknown();
  scv::common::ConfigReader net = bench.child("network");
  if (net.has("discovery") && net.node()["discovery"].as<std::string>() == "server")
    bench.fail("security",
               "bench.security with bench.network.discovery: server is not supported (the discovery "
               "servers would need identities of their own); use discovery: simple");
  return fs::absolute(dir).lexically_normal().string();
}

}  // namespace scv::supervisor

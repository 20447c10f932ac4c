// DDS Security of the bench (docs/security.md): the keystore `scvbench security init` writes, the
// check that refuses bad files before anything starts, and the secured bench: the same lockstep
// recordings as without security, and only authenticated, authorised participants take part.
//
// Domains 176..179 (one per test that runs a bench or a participant); keystores and run
// directories under build/test-runs/security, removed when every test passed.
#include <gtest/gtest.h>
#include <openssl/pem.h>
#include <openssl/x509.h>
#include <sys/stat.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <thread>

#include "bench_test_support.hpp"
#include "scv/dds/participant.hpp"
#include "scv/supervisor/security.hpp"

namespace {
using namespace scv::test;
using scv::dds::DdsError;
using scv::dds::Participant;
using scv::dds::SecurityConfig;

const fs::path kRoot = testRunsRoot("security");
const char* kDeterministic[] = {"plant_truth.csv", "sensor_sample.csv", "control_command.csv", "actuator_state.csv"};

// Each test's files (keystores, runs, the commands' stderr) in a directory of its own, removed when
// the test passed (kept for reading otherwise). Its own: ctest runs the tests in parallel processes.
fs::path root() { return kRoot / ::testing::UnitTest::GetInstance()->current_test_info()->name(); }
class RemoveFilesOfPassedTests : public ::testing::EmptyTestEventListener {
  void OnTestEnd(const ::testing::TestInfo& t) override {
    if (t.result()->Passed()) fs::remove_all(kRoot / t.name());
  }
};
const bool kListening = [] {
  ::testing::UnitTest::GetInstance()->listeners().Append(new RemoveFilesOfPassedTests);
  return true;
}();

// A new keystore made by the command under test.
fs::path newKeystore(const std::string& name) {
  const fs::path d = freshDir(root(), name);
  const auto r = scvbench({"security", "init", d.string()}, root() / (name + ".init.err"));
  EXPECT_EQ(r.code, 0) << r.err;
  return d;
}

// Replaces `identity`'s certificate by one of the same subject and key, signed by the keystore's
// CA, that expired yesterday.
void expireCertificate(const fs::path& ks, const std::string& identity) {
  const SecurityConfig s{ks.string(), identity};
  auto readPem = [](const fs::path& p, auto fn) {
    FILE* f = std::fopen(p.c_str(), "r");
    EXPECT_NE(f, nullptr) << p;
    auto v = fn(f);
    std::fclose(f);
    return v;
  };
  X509* ca = readPem(s.caFile(), [](FILE* f) { return PEM_read_X509(f, nullptr, nullptr, nullptr); });
  EVP_PKEY* ca_key = readPem(ks / "ca.key", [](FILE* f) { return PEM_read_PrivateKey(f, nullptr, nullptr, nullptr); });
  X509* old = readPem(s.certificateFile(), [](FILE* f) { return PEM_read_X509(f, nullptr, nullptr, nullptr); });
  ASSERT_TRUE(ca && ca_key && old);
  X509* c = X509_new();
  X509_set_version(c, 2);
  ASN1_INTEGER_set(X509_get_serialNumber(c), 4242);
  X509_gmtime_adj(X509_getm_notBefore(c), -2 * 86400);
  X509_gmtime_adj(X509_getm_notAfter(c), -86400);
  X509_set_subject_name(c, X509_get_subject_name(old));
  X509_set_issuer_name(c, X509_get_subject_name(ca));
  X509_set_pubkey(c, X509_get0_pubkey(old));
  ASSERT_GT(X509_sign(c, ca_key, EVP_sha256()), 0);
  FILE* out = std::fopen(s.certificateFile().c_str(), "w");
  ASSERT_NE(out, nullptr);
  PEM_write_X509(out, c);
  std::fclose(out);
  X509_free(c);
  X509_free(old);
  X509_free(ca);
  EVP_PKEY_free(ca_key);
}

// One byte of the signed document changed (the first 'scv_' topic name's 's' -> 'S').
void tamper(const fs::path& signed_file) {
  std::string t = readFile(signed_file);
  const size_t p = t.find("<topic>scv_");
  ASSERT_NE(p, std::string::npos) << signed_file;
  t[p + 7] = 'S';
  std::ofstream(signed_file, std::ios::binary | std::ios::trunc) << t;
}

// `scvbench run` of step.yaml with the keystore: exit 2 naming `file`, and no service started
// (the run directory holds no service log).
void expectRefusedBeforeStart(const fs::path& ks, const std::string& name, const fs::path& file,
                              const std::string& reason) {
  const fs::path out = freshDir(root(), name);
  const auto r = runScenario(kScenarioDir / "step.yaml", out, 176, setArgs({"bench.security.dir=" + ks.string()}));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("bench.security.dir"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(file.string() + ": " + reason), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out / "logs")) << "a service was started";
  fs::remove_all(out);
  fs::remove(out.string() + ".err");
  fs::remove(out.string() + ".err.out");
}

TEST(SecurityKeystore, InitWritesTheDocumentedFilesAndItChecksOk) {
  const fs::path ks = newKeystore("ks-init");
  struct stat st {};
  ASSERT_EQ(::stat(ks.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0700u);
  for (const char* f : {"ca.pem", "ca.key", "governance.xml", "governance.p7s"})
    EXPECT_TRUE(fs::is_regular_file(ks / f)) << f;
  ASSERT_EQ(::stat((ks / "ca.key").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u) << "the CA's key is the owner's alone";
  const std::vector<std::string> ids = {"plant",      "sensor-emulator", "mpc", "actuator-gateway",
                                        "supervisor", "operator"};
  EXPECT_EQ(scv::supervisor::securityIdentities(), ids);
  for (const auto& id : ids)
    for (const char* f : {"cert.pem", "key.pem", "permissions.xml", "permissions.p7s"})
      EXPECT_TRUE(fs::is_regular_file(ks / "identities" / id / f)) << id << "/" << f;
  EXPECT_FALSE(fs::exists(ks / "identities" / "fin-servo")) << "the fin servo is on CAN, not DDS";
  const std::string gov = readFile(ks / "governance.p7s");
  EXPECT_NE(gov.find("multipart/signed"), std::string::npos) << "S/MIME, as the DDS Security spec has it";
  EXPECT_NE(gov.find("<allow_unauthenticated_participants>false"), std::string::npos);
  EXPECT_NE(gov.find("<discovery_protection_kind>ENCRYPT"), std::string::npos);
  EXPECT_NE(gov.find("<data_protection_kind>ENCRYPT"), std::string::npos);
  auto r = scvbench({"security", "check", ks.string()}, root() / "ks-init.check.err");
  EXPECT_EQ(r.code, 0) << r.err;
  r = scvbench({"security", "init", ks.string()}, root() / "ks-init.again.err");
  EXPECT_EQ(r.code, 2) << "a keystore is never overwritten";
  EXPECT_NE(r.err.find("not an empty directory"), std::string::npos) << r.err;
  fs::remove_all(ks);
}

TEST(SecurityKeystore, EachIdentityMayPublishOnlyItsOwnTopics) {
  const auto publishers = [](const std::string& topic) {
    std::vector<std::string> who;
    for (const auto& id : scv::supervisor::securityIdentities()) {
      const auto g = scv::supervisor::grantsOf(id);
      if (std::find(g.publish.begin(), g.publish.end(), topic) != g.publish.end()) who.push_back(id);
    }
    return who;
  };
  using V = std::vector<std::string>;
  EXPECT_EQ(publishers("scv_control_command"), V{"mpc"});
  EXPECT_EQ(publishers("scv_actuator_state"), V{"actuator-gateway"});
  EXPECT_EQ(publishers("scv_plant_truth"), V{"plant"});
  EXPECT_EQ(publishers("scv_sensor_sample"), V{"sensor-emulator"});
  EXPECT_EQ(publishers("scv_bench_clock"), V{"supervisor"});
  EXPECT_EQ(publishers("scv_fault_command"), V{"operator"});
  EXPECT_EQ(publishers("scv_topic_mark_command"), (V{"mpc", "supervisor"}));
  const auto op = scv::supervisor::grantsOf("operator");
  EXPECT_EQ(op.publish, V{"scv_fault_command"});
  // the operator reads what the dashboard shows, nothing it could act on
  EXPECT_EQ(op.subscribe, (V{"scv_plant_truth", "scv_sensor_sample", "scv_control_command", "scv_actuator_state",
                             "scv_service_status", "scv_bench_event"}));
  const auto gw = scv::supervisor::grantsOf("actuator-gateway");
  EXPECT_NE(std::find(gw.subscribe.begin(), gw.subscribe.end(), "scv_control_command"), gw.subscribe.end());
  EXPECT_THROW(scv::supervisor::grantsOf("fin-servo"), std::out_of_range);

  // what is signed is what grantsOf says
  const fs::path ks = newKeystore("ks-grants");
  const std::string mpc = readFile(ks / "identities/mpc/permissions.p7s");
  EXPECT_NE(mpc.find("<subject_name>CN=mpc</subject_name>"), std::string::npos) << mpc;
  const size_t pub = mpc.find("<publish>"), sub = mpc.find("<subscribe>");
  ASSERT_TRUE(pub != std::string::npos && sub != std::string::npos && pub < sub);
  EXPECT_NE(mpc.substr(pub, sub - pub).find("<topic>scv_control_command</topic>"), std::string::npos);
  EXPECT_EQ(mpc.substr(pub, sub - pub).find("scv_actuator_state"), std::string::npos);
  EXPECT_NE(mpc.find("<default>DENY</default>"), std::string::npos);
  fs::remove_all(ks);
}

TEST(SecurityKeystore, AHostIsGivenOnlyItsOwnServicesIdentities) {
  using V = std::vector<std::string>;
  EXPECT_EQ(scv::supervisor::keystoreFilesFor({"mpc"}),
            (V{"ca.pem", "governance.p7s", "identities/mpc/cert.pem", "identities/mpc/key.pem",
               "identities/mpc/permissions.p7s"}));
  const V two = scv::supervisor::keystoreFilesFor({"plant", "sensor-emulator"});
  EXPECT_EQ(two.size(), 8u);
  for (const auto& f : two) {
    EXPECT_NE(f, "ca.key");
    EXPECT_EQ(f.find("identities/mpc"), std::string::npos) << f;
  }
}

TEST(SecurityKeystore, MissingExpiredForeignOrTamperedFilesFailTheRunBeforeAnythingStarts) {
  const fs::path ks = newKeystore("ks-bad");
  const SecurityConfig mpc{ks.string(), "mpc"};

  // missing
  fs::rename(mpc.keyFile(), mpc.keyFile() + ".away");
  expectRefusedBeforeStart(ks, "run-missing", mpc.keyFile(), "cannot read: No such file or directory");
  fs::rename(mpc.keyFile() + ".away", mpc.keyFile());

  // expired
  const std::string good_cert = readFile(mpc.certificateFile());
  expireCertificate(ks, "mpc");
  expectRefusedBeforeStart(ks, "run-expired", mpc.certificateFile(), "certificate has expired");
  std::ofstream(mpc.certificateFile(), std::ios::trunc) << good_cert;

  // issued by another bench's CA
  const fs::path other = newKeystore("ks-other");
  fs::copy_file(other / "identities/mpc/cert.pem", mpc.certificateFile(), fs::copy_options::overwrite_existing);
  fs::copy_file(other / "identities/mpc/key.pem", mpc.keyFile(), fs::copy_options::overwrite_existing);
  // (both CAs are named alike: OpenSSL finds the issuer by name, then its signature fails)
  expectRefusedBeforeStart(ks, "run-foreign", mpc.certificateFile(),
                           "certificate signature failure (not issued by the CA of " + (ks / "ca.pem").string() + ")");
  fs::remove_all(other);

  // one byte of the plant's signed permissions changed (the mpc's files are still the other CA's:
  // the plant is checked first)
  const SecurityConfig plant{ks.string(), "plant"};
  tamper(plant.permissionsFile());
  expectRefusedBeforeStart(ks, "run-tampered", plant.permissionsFile(), "signature does not verify");
  const auto r = scvbench({"security", "check", ks.string(), "plant"}, root() / "ks-bad.check.err");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(plant.permissionsFile() + ": signature does not verify"), std::string::npos) << r.err;
  fs::remove_all(ks);
}

TEST(SecurityKeystore, ABadSecuritySectionIsBadInput) {
  const fs::path out = freshDir(root(), "run-bad-section");
  auto r = runScenario(kScenarioDir / "step.yaml", out, 176,
                       setArgs({"bench.security.dir=/nonexistent/keys", "bench.security.file=x"}));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("bench.security.file"), std::string::npos) << r.err;
  r = runScenario(kScenarioDir / "step.yaml", out, 176, setArgs({"bench.security.file=x"}));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("key 'bench.security.dir': missing required key"), std::string::npos) << r.err;
  r = runScenario(kScenarioDir / "step.yaml", out, 176,
                  setArgs({"bench.security.dir=/nonexistent/keys", "bench.network.discovery=server",
                           "bench.network.servers=[\"0@127.0.0.1:11811\"]"}));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("discovery: server is not supported"), std::string::npos) << r.err;
  r = runScenario(kScenarioDir / "step.yaml", out, 176, setArgs({"bench.security.dir=/nonexistent/keys"}));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("/nonexistent/keys/ca.pem: cannot read: No such file or directory"), std::string::npos) << r.err;
  fs::remove_all(out);
  fs::remove(out.string() + ".err");
  fs::remove(out.string() + ".err.out");
}

TEST(SecurityKeystore, FastDdsRefusesAParticipantWithTamperedPermissions) {
  const fs::path ks = newKeystore("ks-fastdds");
  // the untouched identity is admitted, and may write what it is granted (so the refusal below is
  // the tampering's)
  {
    Participant p(179, "operator", scv::dds::defaultQosFile(), {}, SecurityConfig{ks.string(), "operator"});
    EXPECT_NO_THROW(p.makeWriter<scv::dds::FaultCommand>());
  }
  tamper(SecurityConfig{ks.string(), "operator"}.permissionsFile());
  try {
    Participant p(179, "operator", scv::dds::defaultQosFile(), {}, SecurityConfig{ks.string(), "operator"});
    ADD_FAILURE() << "a participant with tampered permissions was created";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("DDS Security refused"), std::string::npos) << e.what();
  }
  fs::remove_all(ks);
}

TEST(SecuredBench, LockstepRecordingsAreByteIdenticalToTheUnsecuredRun) {
  const fs::path ks = newKeystore("ks-lockstep");
  const fs::path plain = freshDir(root(), "lockstep-plain"), secured = freshDir(root(), "lockstep-secured");
  const fs::path scenario = kScenarioDir / "hil-step.yaml";
  auto r = runScenario(scenario, plain, 177, setArgs({"mpc.controller=baseline"}));
  ASSERT_EQ(r.code, 0) << r.err;
  r = runScenario(scenario, secured, 177, setArgs({"mpc.controller=baseline", "bench.security.dir=" + ks.string()}));
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : kDeterministic) {
    const std::string a = readFile(plain / f), b = readFile(secured / f);
    EXPECT_GT(a.size(), 1000u) << f;
    EXPECT_TRUE(a == b) << f << " differs between the unsecured and the secured run";
  }
  // the secured run was secured: its resolved scenario names the keystore
  EXPECT_NE(readFile(secured / "scenario.resolved.yaml").find(ks.string()), std::string::npos);
  EXPECT_NE(readFile(secured / "summary.json").find("\"completed\": true"), std::string::npos);
  for (const auto& d : {plain, secured}) {
    fs::remove_all(d);
    fs::remove(d.string() + ".err");
    fs::remove(d.string() + ".err.out");
  }
  fs::remove_all(ks);
}

TEST(SecuredBench, OnlyAuthenticatedAuthorisedParticipantsTakePart) {
  const fs::path ks = newKeystore("ks-live");
  const fs::path d = freshDir(root(), "live");
  const fs::path state = root() / "live-state" / "current.json";
  fs::remove_all(state.parent_path());
  ::setenv("SCVBENCH_UP_STATE", state.c_str(), 1);  // inherited by every scvbench below
  const pid_t up = startScvbench({"up", (kScenarioDir / "step.yaml").string(), "--out", d.string(), "--domain", "178",
                                  "--set", "reference.amplitude_m=0", "--set", "bench.security.dir=" + ks.string()},
                                 root() / "live-up.err");
  for (int i = 0; i < 600 && !fs::exists(state); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(fs::exists(state)) << readFile(root() / "live-up.err");
  EXPECT_NE(readFile(state).find(ks.string()), std::string::npos) << "the operator commands find the keystore";

  {
    // No certificate: the bench's participants never match it, it reads nothing and its command
    // reaches no one (discovery of a secured participant needs authentication first).
    // An unsecured peer of its own on the same domain is the control: the intruder does discover
    // and match that one.
    Participant intruder(178, "intruder");
    Participant peer(178, "peer");
    auto truth = intruder.makeReader<scv::dds::PlantTruth>();
    truth->start();
    auto command = intruder.makeWriter<scv::dds::ControlCommand>();
    auto faults = intruder.makeWriter<scv::dds::FaultCommand>();
    auto peer_truth = peer.makeWriter<scv::dds::PlantTruth>();
    std::this_thread::sleep_for(std::chrono::seconds(3));
    EXPECT_EQ(truth->matchedWriters(), 1) << "only the unsecured peer's writer";
    EXPECT_EQ(truth->received(), 0u);
    EXPECT_EQ(command->matchedReaders(), 0);
    EXPECT_EQ(faults->matchedReaders(), 0);
    scv::dds::ControlCommand c;
    c.delta_f_rad(0.4);
    for (int i = 0; i < 10; ++i) EXPECT_TRUE(command->publish(c)) << "written, to no one";
  }
  {
    // A valid certificate whose permissions do not grant ControlCommand (the operator's): Fast
    // DDS's access control refuses to create the writer.
    Participant op(178, "scvbench", scv::dds::defaultQosFile(), {}, SecurityConfig{ks.string(), "operator"});
    try {
      op.makeWriter<scv::dds::ControlCommand>();
      ADD_FAILURE() << "the operator could create a ControlCommand writer";
    } catch (const DdsError& e) {
      EXPECT_NE(std::string(e.what()).find("not allowed by the permissions of identity 'operator'"), std::string::npos)
          << e.what();
    }
    // ... while the writer it is granted matches the four services' and the recorder's readers:
    // discovery on this secured domain works, for an authenticated participant
    auto faults = op.makeWriter<scv::dds::FaultCommand>();
    EXPECT_TRUE(faults->waitMatched(5, std::chrono::seconds(10))) << faults->matchedReaders() << " of 5 matched";
    // A service's identity (the mpc's) may not write fault commands.
    Participant mpc(178, "mpc", scv::dds::defaultQosFile(), {}, SecurityConfig{ks.string(), "mpc"});
    EXPECT_THROW(mpc.makeWriter<scv::dds::FaultCommand>(), DdsError);
  }

  // The operator's files are checked before inject publishes: a missing key is bad input naming it.
  const SecurityConfig op{ks.string(), "operator"};
  fs::rename(op.keyFile(), op.keyFile() + ".away");
  auto r = scvbench({"inject", "sensor.nan", "--target", "theta", "--id", "no-key"}, root() / "live-inject-nokey.err");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find(op.keyFile() + ": cannot read"), std::string::npos) << r.err;
  fs::rename(op.keyFile() + ".away", op.keyFile());

  // The operator's command: injected, applied, in the ledger.
  r = scvbench({"inject", "sensor.nan", "--target", "theta", "--id", "sec-nan", "--for", "0.2"},
               root() / "live-inject.err");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, "sec-nan\n");
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  r = scvbench({"down"}, root() / "live-down.err");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(waitExit(up), 0) << readFile(root() / "live-up.err");
  ::unsetenv("SCVBENCH_UP_STATE");

  const std::string summary = readFile(d / "summary.json");
  const std::string e = faultEntry(summary, "sec-nan");
  ASSERT_FALSE(e.empty()) << summary;
  EXPECT_EQ(jsonField(e, "origin"), "\"live\"");
  EXPECT_EQ(faultEntry(summary, "no-key"), "") << "the refused command never reached the bench";
  EXPECT_GT(num(jsonField(e, "injected_at_s")), 0.0);
  // the intruder's command reached no one: the recorder, which reads every ControlCommand the
  // gateway could read, holds only the mpc's (Writer stamps header.source with the participant's)
  const CsvRows cmd = readCsv(d / "control_command.csv");
  ASSERT_GT(cmd.size(), 10u);
  const size_t src = column(cmd[0], "source");
  for (size_t i = 1; i < cmd.size(); ++i) ASSERT_EQ(cmd[i][src], "mpc") << "row " << i;
  fs::remove_all(d);
  fs::remove_all(state.parent_path());
  fs::remove_all(ks);
}

}  // namespace

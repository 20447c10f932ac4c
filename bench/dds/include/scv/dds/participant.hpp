#pragma once
// Thin typed wrappers over Fast DDS: a participant created from the bench's XML profile, and typed
// writers/readers per topic (TopicTraits). Services and the supervisor use only these.
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "scv/dds/input_deadline.hpp"
#include "scv/dds/topics.hpp"

namespace scv::dds {

// Default QoS file: SCV_QOS_FILE in the environment, else the source tree's config/qos.
std::string defaultQosFile();

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Where a participant talks (docs/deploy.md). The default (every field empty) is the XML
// profile's transport unchanged: UDPv4 on 127.0.0.1, unicast initial peers on 127.0.0.1.
struct DiscoveryServer {
  int id = 0;  // the server's id (`fastdds discovery -i ID`): it fixes the server's GUID prefix
  std::string address;
  int port = 11811;
  std::string str() const;  // ID@ADDRESS:PORT
};
struct NetworkConfig {
  // Allow-list of this host's IPv4 addresses the participant may use (Fast DDS's interface
  // white list; its unicast locators are these addresses). Empty: 127.0.0.1.
  std::vector<std::string> interfaces;
  // Simple discovery: the unicast initial peers (participant ids 0..11 at each). Empty: the
  // interfaces.
  std::vector<std::string> peers;
  // Not empty: discovery through these Fast DDS Discovery Servers (this participant a client of
  // each: the first is the primary, the others backups that keep discovery alive without it).
  std::vector<DiscoveryServer> servers;

  bool isDefault() const { return interfaces.empty() && peers.empty() && servers.empty(); }
  // The options a service gets on its command line for this configuration (parseServiceArgs):
  // --interface A ... --peer B ... --discovery-server ID@ADDRESS:PORT ...
  std::vector<std::string> args() const;
};
// DDS Security (docs/security.md): which identity of which keystore a participant authenticates
// with. The keystore (`scvbench security init DIR`) holds the bench CA, the signed governance and,
// per identity, a key, a certificate and signed permissions. Default (dir empty): no security.
struct SecurityConfig {
  std::string dir;       // the keystore
  std::string identity;  // plant, sensor-emulator, mpc, actuator-gateway, supervisor, operator
  bool enabled() const { return !dir.empty(); }
  // The files Fast DDS's builtin plugins read (the identity CA is also the permissions CA).
  std::string caFile() const { return dir + "/ca.pem"; }
  std::string governanceFile() const { return dir + "/governance.p7s"; }
  std::string identityDir() const { return dir + "/identities/" + identity; }
  std::string certificateFile() const { return identityDir() + "/cert.pem"; }
  std::string keyFile() const { return identityDir() + "/key.pem"; }
  std::string permissionsFile() const { return identityDir() + "/permissions.p7s"; }
};

// The inverse of NetworkConfig::args(); throws std::invalid_argument naming the bad option.
NetworkConfig parseNetworkArgs(const std::vector<std::string>& args);
// Dotted-quad IPv4 address (no names: a rig's addresses are fixed and name lookup can stall).
bool isIpv4Address(const std::string& s);
// "ID@ADDRESS:PORT" (":PORT" optional); throws std::invalid_argument naming the text.
DiscoveryServer parseDiscoveryServer(const std::string& s);

template <class T>
class Writer;
template <class T>
class Reader;

inline double durationS(const eprosima::fastrtps::Duration_t& d) { return d.seconds + d.nanosec * 1e-9; }
inline eprosima::fastrtps::Duration_t deadlineDuration(double s) {
  const auto ns = static_cast<int64_t>(s * 1e9 + 0.5);
  return eprosima::fastrtps::Duration_t(static_cast<int32_t>(ns / 1000000000), static_cast<uint32_t>(ns % 1000000000));
}

class Participant {
 public:
  // Loads `qos_file` (once per process) and creates a participant of profile scv_participant on
  // `domain`, its transport and discovery replaced by `network` unless that is the default, with
  // DDS Security's builtin plugins when `security` is enabled (a writer or reader its permissions
  // do not allow then fails to be created: DdsError). `source` is stamped into every sample this
  // participant's writers publish.
  Participant(int domain, std::string source, const std::string& qos_file = defaultQosFile(),
              const NetworkConfig& network = {}, const SecurityConfig& security = {});
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  template <class T>
  std::unique_ptr<Writer<T>> makeWriter(const std::string& topic_name = TopicTraits<T>::kName) {
    return std::make_unique<Writer<T>>(*this, topic_name);
  }
  template <class T>
  std::unique_ptr<Reader<T>> makeReader(const std::string& topic_name = TopicTraits<T>::kName) {
    return std::make_unique<Reader<T>>(*this, topic_name);
  }

  const std::string& source() const { return source_; }
  int domain() const { return domain_; }
  // The DDS Security identity this participant authenticates with ("" without security).
  const std::string& securityIdentity() const { return security_identity_; }
  // Why a writer or reader may be refused: with security, its identity's permissions.
  std::string refusalReason() const {
    return security_identity_.empty()
               ? std::string()
               : " (DDS Security: not allowed by the permissions of identity '" + security_identity_ + "')";
  }

  // DDS DEADLINE on every data input read through this participant (scv/dds/input_deadline.hpp):
  // call before the readers are started (a real-time service's ServiceNode does).
  void requestInputDeadlines() { input_deadlines_requested_ = true; }
  bool inputDeadlinesRequested() const { return input_deadlines_requested_; }
  // The scenario's publishing periods: the data writers and deadline readers made afterwards use
  // kDeadlinePeriods of their topic's period instead of the XML profiles' (8 ms tick) period.
  void setDataPeriods(const DataPeriods& p) { data_periods_ = p; }
  // The DEADLINE of `topic`'s writers and deadline readers, s (0: the profile's).
  double dataDeadlineS(const std::string& topic) const { return data_periods_.deadlineS(topic); }
  // The deadline counters of the readers started so far (one per data input).
  std::vector<std::shared_ptr<InputDeadlineStatus>> inputDeadlines() {
    std::lock_guard lk(topics_mutex_);
    return input_deadlines_;
  }
  std::shared_ptr<InputDeadlineStatus> addInputDeadline(const std::string& topic, const std::string& writer) {
    std::lock_guard lk(topics_mutex_);
    input_deadlines_.push_back(std::make_shared<InputDeadlineStatus>(topic, writer));
    return input_deadlines_.back();
  }

  // DDS LIVELINESS of the data writers (MANUAL_BY_TOPIC, scv_data_writer; each write asserts it):
  // the heartbeat thread also asserts it for every data writer of this participant, so the lease
  // means "the writing process runs" even while a writer is silent (start-up, a held output).
  // Not AUTOMATIC: Fast DDS 2.9.1 never reports a killed AUTOMATIC writer lost (bug #4373).
  void assertDataWriterLiveliness() {
    std::lock_guard lk(data_writers_mutex_);
    for (auto* w : data_writers_) w->assert_liveliness();
  }
  void addDataWriter(eprosima::fastdds::dds::DataWriter* w) {
    std::lock_guard lk(data_writers_mutex_);
    data_writers_.push_back(w);
  }
  void removeDataWriter(eprosima::fastdds::dds::DataWriter* w) {
    std::lock_guard lk(data_writers_mutex_);
    data_writers_.erase(std::remove(data_writers_.begin(), data_writers_.end(), w), data_writers_.end());
  }

  // internal, used by Writer/Reader
  // A type has one topic (TopicTraits<T>::kName) except TopicMark, which has one per data topic
  // (topicMarkName): another name gives another topic of the same type.
  template <class T>
  eprosima::fastdds::dds::Topic* topic(const std::string& name = TopicTraits<T>::kName) {
    return topicFor(name.c_str(), [] { return new typename TopicTraits<T>::PubSubType(); });
  }
  eprosima::fastdds::dds::Publisher* publisher() { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() { return subscriber_; }

 private:
  eprosima::fastdds::dds::Topic* topicFor(const char* name,
                                          const std::function<eprosima::fastdds::dds::TopicDataType*()>& make);
  int domain_;
  std::string source_;
  std::string security_identity_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::mutex topics_mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
  bool input_deadlines_requested_ = false;
  DataPeriods data_periods_;
  std::vector<std::shared_ptr<InputDeadlineStatus>> input_deadlines_;
  std::mutex data_writers_mutex_;
  std::vector<eprosima::fastdds::dds::DataWriter*> data_writers_;
};

// Publishes samples of T; stamps header.seq (0, 1, 2, ...) and header.source.
template <class T>
class Writer : public eprosima::fastdds::dds::DataWriterListener {
 public:
  explicit Writer(Participant& p, const std::string& topic_name = TopicTraits<T>::kName) : participant_(p) {
    // data topics offer the DDS deadline that real-time inputs request (scv/dds/input_deadline.hpp)
    const char* profile = DeadlineInput<T>::kWatched ? profiles::kDataWriter : TopicTraits<T>::kWriterProfile;
    const auto mask = eprosima::fastdds::dds::StatusMask::publication_matched();
    double deadline_s = 0.0;
    if constexpr (DeadlineInput<T>::kWatched) deadline_s = p.dataDeadlineS(DeadlineInput<T>::kTopic);
    if (deadline_s > 0.0) {
      // the profile's QoS with the scenario's DEADLINE (input_deadline.hpp, kDeadlinePeriods)
      eprosima::fastdds::dds::DataWriterQos qos;
      if (p.publisher()->get_datawriter_qos_from_profile(profile, qos) !=
          eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
        throw DdsError(std::string("QoS profile ") + profile + " not found");
      qos.deadline().period = deadlineDuration(deadline_s);
      writer_ = p.publisher()->create_datawriter(p.template topic<T>(topic_name), qos, this, mask);
    } else {
      writer_ = p.publisher()->create_datawriter_with_profile(p.template topic<T>(topic_name), profile, this, mask);
    }
    if (!writer_) throw DdsError("cannot create writer for " + topic_name + p.refusalReason());
    if constexpr (DeadlineInput<T>::kWatched) p.addDataWriter(writer_);
  }
  ~Writer() override {
    if constexpr (DeadlineInput<T>::kWatched) participant_.removeDataWriter(writer_);
    participant_.publisher()->delete_datawriter(writer_);
  }

  // The DDS DEADLINE period this writer offers, s.
  double offeredDeadlineS() const { return durationS(writer_->get_qos().deadline().period); }

  // Stamps and publishes; returns false if the middleware refused (e.g. history full past the
  // QoS max_blocking_time).
  bool publish(T& sample) {
    sample.header().seq(next_seq_);
    sample.header().source(participant_.source());
    if (!writer_->write(&sample)) return false;
    ++next_seq_;
    return true;
  }
  // For a sample that passes a communication-fault queue before it is written: stamps header.seq
  // and source now (a dropped sample then leaves a gap in seq, a duplicate repeats its seq) ...
  void stamp(T& sample) {
    sample.header().seq(next_seq_++);
    sample.header().source(participant_.source());
  }
  // ... and writes it as stamped. false if the middleware refused.
  bool publishStamped(T& sample) { return static_cast<bool>(writer_->write(&sample)); }
  uint64_t published() const { return next_seq_; }
  int matchedReaders() const { return matched_.load(); }
  // Blocks until at least n readers matched or the timeout passed.
  bool waitMatched(int n, std::chrono::milliseconds timeout) {
    std::unique_lock lk(m_);
    return cv_.wait_for(lk, timeout, [&] { return matched_.load() >= n; });
  }
  // Blocks until every published sample is acknowledged by every matched reliable reader.
  bool waitAcknowledged(std::chrono::milliseconds timeout) {
    eprosima::fastrtps::Duration_t d(static_cast<double>(timeout.count()) / 1000.0);
    return writer_->wait_for_acknowledgments(d) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }

  void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                              const eprosima::fastdds::dds::PublicationMatchedStatus& s) override {
    {
      std::lock_guard lk(m_);
      matched_ = s.current_count;
    }
    cv_.notify_all();
  }

 private:
  Participant& participant_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  uint64_t next_seq_ = 0;
  std::atomic<int> matched_{0};
  std::mutex m_;
  std::condition_variable cv_;
};

// Receives samples of T into a queue (taken by the middleware's listener thread).
// Lockstep code waits for the next sample (waitNext); real-time code reads the newest (takeLatest).
// An optional callback sees every sample as it arrives (the recorder), with the writer's handle.
template <class T>
class Reader : public eprosima::fastdds::dds::DataReaderListener {
 public:
  using Handle = eprosima::fastdds::dds::InstanceHandle_t;
  using SampleCallback = std::function<void(const T&, const Handle& writer)>;
  // liveliness changed: (alive_count_change, not_alive_count_change, handle of the writer)
  using LivelinessCallback = std::function<void(int, int, const Handle&)>;

  explicit Reader(Participant& p, const std::string& topic_name = TopicTraits<T>::kName)
      : participant_(p), topic_name_(topic_name) {}
  ~Reader() override {
    if (reader_) participant_.subscriber()->delete_datareader(reader_);
  }
  // Creates the DDS reader; callbacks must be set before (they are read by the listener thread).
  void start(SampleCallback on_sample = {}, LivelinessCallback on_liveliness = {}, bool queue = true) {
    on_sample_ = std::move(on_sample);
    on_liveliness_ = std::move(on_liveliness);
    queue_samples_ = queue;
    const char* profile = TopicTraits<T>::kReaderProfile;
    double deadline_s = 0.0;  // > 0: the scenario's DEADLINE instead of the profile's
    if constexpr (DeadlineInput<T>::kWatched) {
      if (participant_.inputDeadlinesRequested()) {
        deadline_ = participant_.addInputDeadline(DeadlineInput<T>::kTopic, DeadlineInput<T>::kWriter);
        profile = profiles::kDeadlineReader;
        deadline_s = participant_.dataDeadlineS(DeadlineInput<T>::kTopic);
      }
    }
    if (deadline_s > 0.0) {
      // the profile's QoS with the scenario's DEADLINE (input_deadline.hpp, kDeadlinePeriods)
      eprosima::fastdds::dds::DataReaderQos qos;
      if (participant_.subscriber()->get_datareader_qos_from_profile(profile, qos) !=
          eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
        throw DdsError(std::string("QoS profile ") + profile + " not found");
      qos.deadline().period = deadlineDuration(deadline_s);
      reader_ = participant_.subscriber()->create_datareader(participant_.template topic<T>(topic_name_), qos, this);
    } else {
      reader_ = participant_.subscriber()->create_datareader_with_profile(participant_.template topic<T>(topic_name_),
                                                                          profile, this);
    }
    if (!reader_) throw DdsError("cannot create reader for " + topic_name_ + participant_.refusalReason());
  }

  // The DDS DEADLINE period this (started) reader requests, s (infinite: none).
  double requestedDeadlineS() const { return durationS(reader_->get_qos().deadline().period); }

  // Next queued sample, waiting up to `timeout`; nullopt on timeout or after interrupt().
  std::optional<T> waitNext(std::chrono::steady_clock::duration timeout) {
    std::unique_lock lk(m_);
    if (!cv_.wait_for(lk, timeout, [&] { return !queue_.empty() || interrupted_; })) return std::nullopt;
    if (queue_.empty()) return std::nullopt;
    T s = std::move(queue_.front());
    queue_.pop_front();
    return s;
  }
  // Drops all queued samples but the newest and returns it (nullopt if none arrived since last call).
  std::optional<T> takeLatest() {
    std::lock_guard lk(m_);
    if (queue_.empty()) return std::nullopt;
    T s = std::move(queue_.back());
    queue_.clear();
    return s;
  }
  // Wakes every waitNext() (shutdown).
  void interrupt() {
    {
      std::lock_guard lk(m_);
      interrupted_ = true;
    }
    cv_.notify_all();
  }
  uint64_t received() const { return received_.load(); }
  int matchedWriters() const { return matched_.load(); }
  bool waitMatched(int n, std::chrono::milliseconds timeout) {
    std::unique_lock lk(m_);
    return cv_.wait_for(lk, timeout, [&] { return matched_.load() >= n; });
  }

  void on_data_available(eprosima::fastdds::dds::DataReader* r) override {
    T sample;
    eprosima::fastdds::dds::SampleInfo info;
    while (r->take_next_sample(&sample, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      if (on_sample_) on_sample_(sample, info.publication_handle);
      ++received_;
      if (deadline_) ++deadline_->received;
      if (queue_samples_) {
        {
          std::lock_guard lk(m_);
          queue_.push_back(sample);
        }
        cv_.notify_all();
      }
    }
  }
  void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& s) override {
    {
      std::lock_guard lk(m_);
      matched_ = s.current_count;
    }
    cv_.notify_all();
  }
  void on_liveliness_changed(eprosima::fastdds::dds::DataReader*,
                             const eprosima::fastdds::dds::LivelinessChangedStatus& s) override {
    if (deadline_) {
      if (s.not_alive_count_change > 0) deadline_->writers_lost += static_cast<uint64_t>(s.not_alive_count_change);
      if (s.alive_count_change > 0) deadline_->writers_alive += static_cast<uint64_t>(s.alive_count_change);
    }
    if (on_liveliness_) on_liveliness_(s.alive_count_change, s.not_alive_count_change, s.last_publication_handle);
  }
  void on_requested_deadline_missed(eprosima::fastdds::dds::DataReader*,
                                    const eprosima::fastdds::dds::RequestedDeadlineMissedStatus& s) override {
    if (deadline_) deadline_->missed = static_cast<uint64_t>(s.total_count);
  }

 private:
  Participant& participant_;
  std::string topic_name_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  SampleCallback on_sample_;
  LivelinessCallback on_liveliness_;
  std::shared_ptr<InputDeadlineStatus> deadline_;  // set when this input requests the DDS deadline
  bool queue_samples_ = true;
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<T> queue_;
  bool interrupted_ = false;
  std::atomic<uint64_t> received_{0};
  std::atomic<int> matched_{0};
};

}  // namespace scv::dds

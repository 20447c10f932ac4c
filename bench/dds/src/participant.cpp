#include "scv/dds/participant.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/log/Log.hpp>

#include <cstdlib>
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

namespace {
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

Participant::Participant(int domain, std::string source, const std::string& qos_file)
    : domain_(domain), source_(std::move(source)) {
  if (domain < 0 || domain > 232) throw DdsError("DDS domain id must be in 0..232, got " + std::to_string(domain));
  // Fast DDS logs warnings to stdout (e.g. about ports of other participants); keep service logs readable.
  Log::SetVerbosity(Log::Kind::Error);
  loadProfilesOnce(qos_file);
  auto* factory = DomainParticipantFactory::get_instance();
  participant_ = factory->create_participant_with_profile(domain, profiles::kParticipant);
  if (!participant_) throw DdsError("cannot create DDS participant on domain " + std::to_string(domain));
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

#include "glocal/transport/participant.h"

#include <cstdlib>
#include <iostream>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#ifndef GLOCAL_SOURCE_DIR
#error "GLOCAL_SOURCE_DIR must be defined by the build"
#endif

namespace glocal::transport {

namespace dds = eprosima::fastdds::dds;

int DomainFromEnvironment() {
  const char* value = std::getenv("GLOCAL_DDS_DOMAIN");
  if (value == nullptr || *value == '\0') return 0;
  char* end = nullptr;
  const long domain = std::strtol(value, &end, 10);
  // 232 is the largest domain whose RTPS ports fit in 16 bits.
  if (*end != '\0' || domain < 0 || domain > 232) {
    std::cerr << "glocal: GLOCAL_DDS_DOMAIN='" << value << "' is not a DDS domain id in 0..232"
              << std::endl;
    std::abort();
  }
  return static_cast<int>(domain);
}

std::filesystem::path ConfigDir() {
  if (const char* dir = std::getenv("GLOCAL_CONFIG_DIR"); dir != nullptr && *dir != '\0') return dir;
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto installed = exe.parent_path().parent_path() / "share" / "glocal" / "config";
    if (std::filesystem::is_directory(installed)) return installed;
  }
  return std::filesystem::path(GLOCAL_SOURCE_DIR) / "config";
}

std::filesystem::path QosProfileFile() {
  if (const char* file = std::getenv("GLOCAL_QOS_FILE"); file != nullptr && *file != '\0') {
    return file;
  }
  return ConfigDir() / "qos" / "glocal.xml";
}

Status LoadQosProfiles() {
  static std::mutex mutex;
  static bool loaded = false;
  static std::string failure;
  std::lock_guard<std::mutex> lock(mutex);
  if (!loaded && failure.empty()) {
    const std::filesystem::path file = QosProfileFile();
    if (!std::filesystem::exists(file)) {
      failure = "QoS profile file " + file.string() + " does not exist (set GLOCAL_CONFIG_DIR)";
    } else if (dds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(
                   file.string()) != ReturnCode_t::RETCODE_OK) {
      failure = "Fast DDS could not load QoS profile file " + file.string();
    } else {
      loaded = true;
    }
  }
  if (!failure.empty()) return Error{failure};
  return Status::Ok();
}

Result<std::unique_ptr<Participant>> Participant::Create(const ParticipantOptions& options) {
  if (Status s = LoadQosProfiles(); !s.ok()) return Error{s.reason()};
  auto* factory = dds::DomainParticipantFactory::get_instance();
  dds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(options.profile, qos) != ReturnCode_t::RETCODE_OK) {
    return Error{"no participant profile '" + options.profile + "' in " + QosProfileFile().string()};
  }
  qos.name(options.name);
  std::unique_ptr<Participant> p(new Participant());
  p->name_ = options.name;
  p->domain_ = options.domain >= 0 ? options.domain : DomainFromEnvironment();
  p->participant_ = factory->create_participant(static_cast<dds::DomainId_t>(p->domain_), qos);
  if (p->participant_ == nullptr) {
    return Error{"could not create DDS participant '" + options.name + "' on domain " +
                 std::to_string(p->domain_)};
  }
  p->publisher_ = p->participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  p->subscriber_ = p->participant_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  if (p->publisher_ == nullptr || p->subscriber_ == nullptr) {
    return Error{"could not create DDS publisher/subscriber for '" + options.name + "'"};
  }
  return p;
}

Participant::~Participant() {
  if (!endpoints_.empty()) {
    std::cerr << "glocal: participant '" << name_ << "' destroyed while endpoint on topic '"
              << endpoints_.front().second.topic << "' is alive; destroy endpoints first"
              << std::endl;
    std::abort();
  }
  if (participant_ != nullptr) {
    participant_->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
}

Result<dds::Topic*> Participant::GetTopic(std::string_view topic_name,
                                          std::unique_ptr<dds::TopicDataType> type) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto& [name, topic] : topics_) {
    if (name == topic_name) {
      if (topic->get_type_name() != type->getName()) {
        return Error{"topic '" + std::string(topic_name) + "' already has type " +
                     topic->get_type_name() + ", not " + type->getName()};
      }
      return topic;
    }
  }
  dds::TypeSupport support(type.release());
  if (support.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
    return Error{"could not register type " + support.get_type_name()};
  }
  dds::Topic* topic = participant_->create_topic(std::string(topic_name), support.get_type_name(),
                                                 dds::TOPIC_QOS_DEFAULT);
  if (topic == nullptr) return Error{"could not create topic '" + std::string(topic_name) + "'"};
  topics_.emplace_back(std::string(topic_name), topic);
  return topic;
}

uint64_t Participant::Register(EndpointInfo info) {
  uint64_t id = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    id = next_id_++;
    endpoints_.emplace_back(id, std::move(info));
  }
  NotifyChange();
  return id;
}

void Participant::Unregister(uint64_t id) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    std::erase_if(endpoints_, [id](const auto& e) { return e.first == id; });
  }
  NotifyChange();
}

std::vector<EndpointInfo> Participant::Endpoints() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<EndpointInfo> out;
  out.reserve(endpoints_.size());
  for (const auto& e : endpoints_) out.push_back(e.second);
  return out;
}

Status Participant::WaitForAllAcknowledgments(std::chrono::nanoseconds timeout) const {
  for (const EndpointInfo& e : Endpoints()) {
    if (!e.is_writer || !e.lockstep || !e.wait_for_acks) continue;
    if (Status s = e.wait_for_acks(timeout); !s.ok()) return s;
  }
  return Status::Ok();
}

void Participant::NotifyChange() { changes_.fetch_add(1); }

}  // namespace glocal::transport

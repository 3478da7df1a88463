#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "glocal/common/result.h"

namespace eprosima::fastdds::dds {
class DomainParticipant;
class Publisher;
class Subscriber;
class DataWriter;
class Topic;
class TopicDataType;
}  // namespace eprosima::fastdds::dds

namespace glocal::transport {

// The DDS domain of this process: GLOCAL_DDS_DOMAIN if set (0..232), else 0. Every test process
// gets its own domain so parallel ctest runs cannot cross-talk. A bad value aborts with a
// message naming the variable.
int DomainFromEnvironment();

// config/ of this installation: GLOCAL_CONFIG_DIR, else <executable>/../share/glocal/config when
// installed, else the source tree's config/.
std::filesystem::path ConfigDir();

// The Fast DDS XML profile file: GLOCAL_QOS_FILE, else ConfigDir()/qos/glocal.xml.
std::filesystem::path QosProfileFile();

// Loads the profile file once per process (idempotent, thread-safe).
Status LoadQosProfiles();

struct ParticipantOptions {
  std::string name;                               // shows up in DDS tools and logs
  int domain = -1;                                // < 0: DomainFromEnvironment()
  std::string profile = "glocal_loopback";        // participant profile in the XML file
};

// A DDS endpoint as the lockstep barrier sees it: its topic, its side, and how many peers it has
// matched. Endpoints register with their participant for their whole lifetime.
struct EndpointInfo {
  std::string topic;
  bool is_writer = false;
  bool lockstep = true;  // takes part in the start-up handshake and the per-step acknowledgments
  std::function<int()> matched;
  std::function<Status(std::chrono::nanoseconds)> wait_for_acks;  // writers only
};

// A DomainParticipant on the loopback-only profile, owning every entity created through it.
// Deleting it deletes all entities, which is what leaves /dev/shm clean.
class Participant {
 public:
  static Result<std::unique_ptr<Participant>> Create(const ParticipantOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  const std::string& name() const { return name_; }
  int domain() const { return domain_; }

  // Topic objects are shared between a participant's endpoints; the type is registered on first use.
  Result<eprosima::fastdds::dds::Topic*> GetTopic(std::string_view topic_name,
                                                  std::unique_ptr<eprosima::fastdds::dds::TopicDataType> type);
  eprosima::fastdds::dds::DomainParticipant& native() { return *participant_; }
  eprosima::fastdds::dds::Publisher& publisher() { return *publisher_; }
  eprosima::fastdds::dds::Subscriber& subscriber() { return *subscriber_; }

  // Endpoint registry (used by the lockstep member). Returns an id for Unregister.
  uint64_t Register(EndpointInfo info);
  void Unregister(uint64_t id);
  std::vector<EndpointInfo> Endpoints() const;

  // Waits until every lockstep writer's samples are acknowledged by all matched readers.
  Status WaitForAllAcknowledgments(std::chrono::nanoseconds timeout) const;

  // Bumped whenever an endpoint is added, removed or (un)matched.
  uint64_t change_count() const { return changes_.load(); }
  void NotifyChange();

 private:
  Participant() = default;

  std::string name_;
  int domain_ = 0;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;

  mutable std::mutex mutex_;
  std::atomic<uint64_t> changes_{0};
  uint64_t next_id_ = 1;
  std::vector<std::pair<uint64_t, EndpointInfo>> endpoints_;
  std::vector<std::pair<std::string, eprosima::fastdds::dds::Topic*>> topics_;
};

}  // namespace glocal::transport

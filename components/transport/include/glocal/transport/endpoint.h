#pragma once

// Non-template plumbing shared by the typed Publisher/Subscriber wrappers.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>

#include "glocal/common/result.h"
#include "glocal/transport/participant.h"

namespace glocal::transport {

struct EndpointOptions {
  // data_writer / data_reader profile in config/qos/glocal.xml: glocal_stream (every sample
  // matters), glocal_state (latest value, late joiners get it), glocal_view (tools, best effort).
  std::string profile = "glocal_stream";
  // History and resource limit, in samples. Big bounded types need small explicit limits: with
  // Fast DDS defaults a 4 MB type asks for a ~21 GB preallocated pool.
  int32_t depth = 16;
  // Instances of a keyed type (one per key value).
  int32_t max_instances = 1;
  // Takes part in the lockstep start-up handshake and per-step acknowledgment wait.
  bool lockstep = true;
  // How long Write() retries a write that Fast DDS refused (full history) before giving up;
  // longer than the participant lease (5 s), so a crashed reader is unmatched first.
  std::chrono::milliseconds write_timeout{15000};
};

namespace detail {

class WriterCore final : public eprosima::fastdds::dds::DataWriterListener {
 public:
  static Result<std::unique_ptr<WriterCore>> Create(
      Participant& participant, std::string_view topic,
      std::unique_ptr<eprosima::fastdds::dds::TopicDataType> type, const EndpointOptions& options);
  ~WriterCore() override;

  Status Write(void* sample);
  Result<void*> Loan();
  void Discard(void* sample);
  int matched() const { return matched_.load(); }
  // Readers matched since creation, counting a reader again when it re-matches (a restart).
  uint64_t matched_total() const { return matched_total_.load(); }
  Status WaitForAcknowledgments(std::chrono::nanoseconds timeout);
  uint64_t written() const { return written_.load(); }
  const std::string& topic() const { return topic_; }
  eprosima::fastdds::dds::DataWriter& native() { return *writer_; }

  void on_publication_matched(eprosima::fastdds::dds::DataWriter* writer,
                              const eprosima::fastdds::dds::PublicationMatchedStatus& info) override;

 private:
  explicit WriterCore(Participant& participant) : participant_(participant) {}
  Participant& participant_;
  std::string topic_;
  EndpointOptions options_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  uint64_t registration_ = 0;
  std::atomic<int> matched_{0};
  std::atomic<uint64_t> matched_total_{0};
  std::atomic<uint64_t> written_{0};
};

class ReaderCore final : public eprosima::fastdds::dds::DataReaderListener {
 public:
  // `on_data` runs on a Fast DDS thread (or, for intra-process delivery, inside the writer's
  // write()): it must only take and enqueue.
  static Result<std::unique_ptr<ReaderCore>> Create(
      Participant& participant, std::string_view topic,
      std::unique_ptr<eprosima::fastdds::dds::TopicDataType> type, const EndpointOptions& options,
      int32_t outstanding_loans, std::function<void()> on_data);
  ~ReaderCore() override;

  int matched() const { return matched_.load(); }
  const std::string& topic() const { return topic_; }
  eprosima::fastdds::dds::DataReader& native() { return *reader_; }
  uint64_t lost() const { return lost_.load(); }

  void on_data_available(eprosima::fastdds::dds::DataReader* reader) override;
  void on_subscription_matched(eprosima::fastdds::dds::DataReader* reader,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& info) override;
  void on_sample_lost(eprosima::fastdds::dds::DataReader* reader,
                      const eprosima::fastdds::dds::SampleLostStatus& status) override;

 private:
  explicit ReaderCore(Participant& participant) : participant_(participant) {}
  Participant& participant_;
  std::string topic_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  std::function<void()> on_data_;
  uint64_t registration_ = 0;
  std::atomic<int> matched_{0};
  std::atomic<uint64_t> lost_{0};
};

}  // namespace detail
}  // namespace glocal::transport

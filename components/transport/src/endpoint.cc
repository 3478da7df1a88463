#include "glocal/transport/endpoint.h"

#include <thread>

#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>

namespace glocal::transport::detail {

namespace dds = eprosima::fastdds::dds;

namespace {

eprosima::fastrtps::Duration_t ToDuration(std::chrono::nanoseconds ns) {
  const auto sec = std::chrono::duration_cast<std::chrono::seconds>(ns);
  return eprosima::fastrtps::Duration_t(static_cast<int32_t>(sec.count()),
                                        static_cast<uint32_t>((ns - sec).count()));
}

template <class Qos>
void ApplyLimits(Qos& qos, const EndpointOptions& options) {
  const int32_t depth = std::max<int32_t>(1, options.depth);
  const int32_t instances = std::max<int32_t>(1, options.max_instances);
  if (qos.history().kind == dds::KEEP_LAST_HISTORY_QOS) {
    qos.history().depth = std::min(qos.history().depth, depth);
    qos.resource_limits().max_samples_per_instance = qos.history().depth;
  } else {
    qos.resource_limits().max_samples_per_instance = depth;
  }
  qos.resource_limits().max_instances = instances;
  qos.resource_limits().max_samples = qos.resource_limits().max_samples_per_instance * instances;
  qos.resource_limits().allocated_samples = qos.resource_limits().max_samples;
}

}  // namespace

Result<std::unique_ptr<WriterCore>> WriterCore::Create(Participant& participant,
                                                       std::string_view topic,
                                                       std::unique_ptr<dds::TopicDataType> type,
                                                       const EndpointOptions& options) {
  Result<dds::Topic*> dds_topic = participant.GetTopic(topic, std::move(type));
  if (!dds_topic.ok()) return Error{dds_topic.reason()};
  dds::DataWriterQos qos;
  if (participant.publisher().get_datawriter_qos_from_profile(options.profile, qos) !=
      ReturnCode_t::RETCODE_OK) {
    return Error{"no data_writer profile '" + options.profile + "' (topic '" + std::string(topic) +
                 "')"};
  }
  ApplyLimits(qos, options);
  // A couple of spare samples so loans and in-flight writes never exhaust the pool.
  qos.resource_limits().extra_samples = 2;
  std::unique_ptr<WriterCore> core(new WriterCore(participant));
  core->topic_ = std::string(topic);
  core->options_ = options;
  core->writer_ = participant.publisher().create_datawriter(*dds_topic, qos, core.get(),
                                                            dds::StatusMask::publication_matched());
  if (core->writer_ == nullptr) {
    return Error{"could not create DDS writer on topic '" + std::string(topic) + "' with profile " +
                 options.profile};
  }
  WriterCore* raw = core.get();
  core->registration_ = participant.Register(EndpointInfo{
      .topic = core->topic_,
      .is_writer = true,
      .lockstep = options.lockstep,
      .matched = [raw] { return raw->matched(); },
      .wait_for_acks = [raw](std::chrono::nanoseconds t) { return raw->WaitForAcknowledgments(t); },
  });
  return core;
}

WriterCore::~WriterCore() {
  participant_.Unregister(registration_);
  if (writer_ != nullptr) {
    writer_->set_listener(nullptr);
    participant_.publisher().delete_datawriter(writer_);
  }
}

Status WriterCore::Write(void* sample) {
  // Fast DDS 2.9.1 can refuse a write on a full KEEP_ALL history (fixed upstream in 2.10.7);
  // the sample was not sent, so retrying is safe.
  const auto deadline = std::chrono::steady_clock::now() + options_.write_timeout;
  while (!writer_->write(sample)) {
    if (std::chrono::steady_clock::now() > deadline) {
      return Error{"write on topic '" + topic_ + "' refused for " +
                   std::to_string(options_.write_timeout.count()) + " ms (readers not keeping up)"};
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  written_.fetch_add(1);
  return Status::Ok();
}

Result<void*> WriterCore::Loan() {
  void* sample = nullptr;
  // A full pool frees up as readers acknowledge, or when a crashed reader is unmatched after
  // its lease (until then it holds samples): wait for that as Write() does.
  const auto deadline = std::chrono::steady_clock::now() + options_.write_timeout;
  ReturnCode_t rc = writer_->loan_sample(sample);
  while (rc == ReturnCode_t::RETCODE_OUT_OF_RESOURCES &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::microseconds(200));
    rc = writer_->loan_sample(sample);
  }
  if (rc != ReturnCode_t::RETCODE_OK || sample == nullptr) {
    return Error{"cannot loan a sample on topic '" + topic_ +
                 "' (zero-copy needs a plain bounded type and a free pool slot), code " +
                 std::to_string(rc())};
  }
  return sample;
}

void WriterCore::Discard(void* sample) { writer_->discard_loan(sample); }

Status WriterCore::WaitForAcknowledgments(std::chrono::nanoseconds timeout) {
  if (writer_->wait_for_acknowledgments(ToDuration(timeout)) != ReturnCode_t::RETCODE_OK) {
    return Error{"samples on topic '" + topic_ + "' not acknowledged within " +
                 std::to_string(std::chrono::duration<double>(timeout).count()) + " s"};
  }
  return Status::Ok();
}

void WriterCore::on_publication_matched(dds::DataWriter*, const dds::PublicationMatchedStatus& info) {
  matched_.store(info.current_count);
  matched_total_.store(static_cast<uint64_t>(info.total_count));
  participant_.NotifyChange();
}

Result<std::unique_ptr<ReaderCore>> ReaderCore::Create(Participant& participant,
                                                       std::string_view topic,
                                                       std::unique_ptr<dds::TopicDataType> type,
                                                       const EndpointOptions& options,
                                                       int32_t outstanding_loans,
                                                       std::function<void()> on_data) {
  Result<dds::Topic*> dds_topic = participant.GetTopic(topic, std::move(type));
  if (!dds_topic.ok()) return Error{dds_topic.reason()};
  dds::DataReaderQos qos;
  if (participant.subscriber().get_datareader_qos_from_profile(options.profile, qos) !=
      ReturnCode_t::RETCODE_OK) {
    return Error{"no data_reader profile '" + options.profile + "' (topic '" + std::string(topic) +
                 "')"};
  }
  ApplyLimits(qos, options);
  if (outstanding_loans > 0) {
    qos.reader_resource_limits().outstanding_reads_allocation.initial =
        static_cast<size_t>(outstanding_loans);
    qos.reader_resource_limits().outstanding_reads_allocation.maximum =
        static_cast<size_t>(outstanding_loans);
  }
  std::unique_ptr<ReaderCore> core(new ReaderCore(participant));
  core->topic_ = std::string(topic);
  core->on_data_ = std::move(on_data);
  dds::StatusMask mask = dds::StatusMask::data_available();
  mask << dds::StatusMask::subscription_matched() << dds::StatusMask::sample_lost();
  core->reader_ = participant.subscriber().create_datareader(*dds_topic, qos, core.get(), mask);
  if (core->reader_ == nullptr) {
    return Error{"could not create DDS reader on topic '" + std::string(topic) + "' with profile " +
                 options.profile};
  }
  ReaderCore* raw = core.get();
  core->registration_ = participant.Register(EndpointInfo{
      .topic = core->topic_,
      .is_writer = false,
      .lockstep = options.lockstep,
      .matched = [raw] { return raw->matched(); },
      .wait_for_acks = {},
  });
  return core;
}

ReaderCore::~ReaderCore() {
  participant_.Unregister(registration_);
  if (reader_ != nullptr) {
    reader_->set_listener(nullptr);
    participant_.subscriber().delete_datareader(reader_);
  }
}

void ReaderCore::on_data_available(dds::DataReader*) { on_data_(); }

void ReaderCore::on_subscription_matched(dds::DataReader*,
                                         const dds::SubscriptionMatchedStatus& info) {
  matched_.store(info.current_count);
  participant_.NotifyChange();
}

void ReaderCore::on_sample_lost(dds::DataReader*, const dds::SampleLostStatus& status) {
  lost_.store(static_cast<uint64_t>(status.total_count));
}

}  // namespace glocal::transport::detail

#pragma once

#include <memory>
#include <string_view>
#include <utility>

#include "glocal/transport/endpoint.h"

namespace glocal::transport {

// A typed DDS writer. `PubSubT` is the fastddsgen type support (e.g.
// glocal_msgs::sim::ClockPubSubType); its data type is PubSubT::type.
template <class PubSubT>
class Publisher {
 public:
  using Message = typename PubSubT::type;

  // A sample lent from the writer's pool (plain bounded types only). Fill it and hand it to
  // Write(); a loan that is never written is returned when it goes out of scope. Delivery is
  // zero-copy when data-sharing carries it (same host, both sides Fast DDS, data-sharing not
  // off); otherwise the loan only saves the writer's copy.
  class Loan {
   public:
    Loan(Loan&& other) noexcept : core_(other.core_), sample_(std::exchange(other.sample_, nullptr)) {}
    Loan& operator=(Loan&&) = delete;
    ~Loan() {
      if (sample_ != nullptr) core_->Discard(sample_);
    }
    Message& operator*() { return *sample_; }
    Message* operator->() { return sample_; }

   private:
    friend class Publisher;
    Loan(detail::WriterCore* core, Message* sample) : core_(core), sample_(sample) {}
    detail::WriterCore* core_;
    Message* sample_;
  };

  static Result<std::unique_ptr<Publisher>> Create(Participant& participant, std::string_view topic,
                                                   EndpointOptions options = {}) {
    auto core = detail::WriterCore::Create(participant, topic, std::make_unique<PubSubT>(), options);
    if (!core.ok()) return Error{core.reason()};
    return std::unique_ptr<Publisher>(new Publisher(std::move(core).value()));
  }

  Status Write(const Message& message) { return core_->Write(const_cast<Message*>(&message)); }

  Result<Loan> Borrow() {
    Result<void*> sample = core_->Loan();
    if (!sample.ok()) return Error{sample.reason()};
    return Loan(core_.get(), static_cast<Message*>(*sample));
  }
  Status Write(Loan&& loan) {
    Message* sample = std::exchange(loan.sample_, nullptr);
    Status s = core_->Write(sample);
    if (!s.ok()) core_->Discard(sample);
    return s;
  }

  int matched_readers() const { return core_->matched(); }
  // Grows whenever a reader matches, including one that re-matches after a restart.
  uint64_t matched_readers_total() const { return core_->matched_total(); }
  Status WaitForAcknowledgments(std::chrono::nanoseconds timeout) {
    return core_->WaitForAcknowledgments(timeout);
  }
  uint64_t written() const { return core_->written(); }
  const std::string& topic() const { return core_->topic(); }

 private:
  explicit Publisher(std::unique_ptr<detail::WriterCore> core) : core_(std::move(core)) {}
  std::unique_ptr<detail::WriterCore> core_;
};

}  // namespace glocal::transport

#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <iostream>
#include <optional>
#include <memory>
#include <mutex>
#include <string_view>
#include <utility>
#include <vector>

#include <fastdds/dds/core/LoanableSequence.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "glocal/transport/convert.h"
#include "glocal/transport/endpoint.h"

namespace glocal::transport {

struct QueueStats {
  uint64_t received = 0;          // samples taken from DDS
  uint64_t dropped_overflow = 0;  // oldest samples dropped because the queue was full
  uint64_t dropped_invalid = 0;   // samples the validator rejected
  uint64_t lost = 0;              // samples DDS reports lost before they reached us
};

namespace detail {
void ReportDrop(const std::string& topic, std::string_view why, uint64_t count);

// The bounded FIFO between a DDS listener and the component's worker, shared by the copying
// and the zero-copy subscriber. `Item` is what one taken sample becomes.
//
// Locking: Fast DDS calls the listener with its reader lock held, so samples are taken from
// DDS without our lock and only pushed under it; the worker never calls into DDS while holding
// it. A sample can count as delivered (acknowledged) once it is taken or even once it sits in
// the DDS history, before it reaches this queue, so the worker also takes directly and waits
// for takes in flight: after Sync(), everything acknowledged to the writer is queued.
template <class Item>
class ReaderQueue {
 public:
  struct Entry {
    SimTime stamp;
    int64_t sequence;  // writer sequence number: orders same-stamp samples deterministically
    Item item;
  };
  // Takes every sample DDS holds (no lock held) and returns them as entries.
  using TakeFn = std::function<void(std::vector<Entry>&)>;

  explicit ReaderQueue(size_t capacity) : capacity_(std::max<size_t>(1, capacity)) {}

  void set_take(TakeFn take, std::string topic, bool warn_on_overflow = true) {
    take_ = std::move(take);
    topic_ = std::move(topic);
    warn_on_overflow_ = warn_on_overflow;
  }

  // Listener side.
  void OnData() {
    TakeAndPush(false);
    available_.notify_all();
  }

  // Worker side: everything already delivered is queued when this returns; returns the lock.
  std::unique_lock<std::mutex> Sync() {
    TakeAndPush(true);
    std::unique_lock<std::mutex> lock(mutex_);
    settled_.wait(lock, [&] { return in_flight_ == 0; });
    return lock;
  }

  // Everything queued, in arrival order.
  std::vector<Item> TakeAll() {
    auto lock = Sync();
    std::vector<Item> out;
    for (Entry& e : entries_) out.push_back(std::move(e.item));
    entries_.clear();
    return out;
  }

  // The entries stamped before `time`, by (stamp, writer sequence); later ones stay queued.
  std::vector<Item> TakeBefore(SimTime time) {
    auto lock = Sync();
    std::vector<Entry> taken;
    std::deque<Entry> keep;
    for (Entry& e : entries_) (e.stamp < time ? taken.emplace_back(std::move(e)) : keep.emplace_back(std::move(e)));
    entries_.swap(keep);
    std::stable_sort(taken.begin(), taken.end(), [](const Entry& a, const Entry& b) {
      return a.stamp != b.stamp ? a.stamp < b.stamp : a.sequence < b.sequence;
    });
    std::vector<Item> out;
    for (Entry& e : taken) out.push_back(std::move(e.item));
    return out;
  }

  std::optional<Item> WaitTake(std::chrono::nanoseconds timeout) {
    auto lock = Sync();
    if (!available_.wait_for(lock, timeout, [&] { return !entries_.empty(); })) return std::nullopt;
    Item item = std::move(entries_.front().item);
    entries_.pop_front();
    return item;
  }

  QueueStats stats() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return stats_;
  }
  void CountInvalid(std::string_view why) {
    std::lock_guard<std::mutex> lock(mutex_);
    ReportDrop(topic_, why, ++stats_.dropped_invalid);
  }
  void Clear() {
    std::lock_guard<std::mutex> lock(mutex_);
    entries_.clear();
  }

 private:
  void TakeAndPush(bool worker) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++in_flight_;
    }
    std::vector<Entry> fresh;
    take_(fresh);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (Entry& e : fresh) {
        ++stats_.received;
        if (entries_.size() >= capacity_) {
          entries_.pop_front();
          ++stats_.dropped_overflow;
          if (warn_on_overflow_) ReportDrop(topic_, "queue full, oldest dropped", stats_.dropped_overflow);
        }
        entries_.push_back(std::move(e));
      }
      --in_flight_;
    }
    settled_.notify_all();
    if (worker) available_.notify_all();
  }

  size_t capacity_;
  TakeFn take_;
  std::string topic_;
  bool warn_on_overflow_ = true;
  mutable std::mutex mutex_;
  std::condition_variable available_;
  std::condition_variable settled_;
  int in_flight_ = 0;
  std::deque<Entry> entries_;
  QueueStats stats_;
};

// Messages to take into, kept between takes (listener and worker may take concurrently).
template <class M>
class SparePool {
 public:
  std::unique_ptr<M> Get() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!spares_.empty()) {
        auto m = std::move(spares_.back());
        spares_.pop_back();
        return m;
      }
    }
    return std::make_unique<M>();
  }
  void Put(std::unique_ptr<M> m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (spares_.size() < 2) spares_.push_back(std::move(m));
  }

 private:
  std::mutex mutex_;
  std::vector<std::unique_ptr<M>> spares_;
};

inline int64_t SequenceOf(const eprosima::fastdds::dds::SampleInfo& info) {
  return info.sample_identity.sequence_number().to64long();
}

template <class M>
SimTime StampOrZero(const M& message) {
  if constexpr (Stamped<M>) {
    return StampOf(message);
  } else {
    return SimTime::Zero();
  }
}
}  // namespace detail

template <class PubSubT>
struct SubscriberOptions {
  using Message = typename PubSubT::type;
  EndpointOptions endpoint;
  size_t queue_capacity = 64;
  // Rejects malformed messages (NaN poses, counts beyond capacity, ...): they are dropped,
  // counted and logged with the reason, never passed on.
  std::function<Status(const Message&)> validate;
  // False for readers that only want the latest samples (progress displays): overflow is then
  // counted but not logged.
  bool warn_on_overflow = true;
};

// A typed DDS reader whose listener only takes (copies) samples into a bounded queue; the
// component's worker drains it.
template <class PubSubT>
class Subscriber {
 public:
  using Message = typename PubSubT::type;
  using Ptr = std::unique_ptr<Message>;

  static Result<std::unique_ptr<Subscriber>> Create(Participant& participant, std::string_view topic,
                                                    SubscriberOptions<PubSubT> options = {}) {
    std::unique_ptr<Subscriber> s(new Subscriber(std::move(options)));
    Subscriber* raw = s.get();
    raw->queue_.set_take([raw](auto& out) { raw->TakeAvailable(out); }, std::string(topic),
                         raw->options_.warn_on_overflow);
    auto core = detail::ReaderCore::Create(participant, topic, std::make_unique<PubSubT>(),
                                           raw->options_.endpoint, 0,
                                           [raw] { raw->queue_.OnData(); });
    if (!core.ok()) return Error{core.reason()};
    s->core_ = std::move(core).value();
    s->live_.store(s->core_.get());
    return s;
  }
  ~Subscriber() {
    live_.store(nullptr);
    core_.reset();
  }

  // Everything received so far, oldest first.
  std::vector<Ptr> TakeAll() { return queue_.TakeAll(); }

  // The messages stamped before `time`, in stamp order; later ones stay queued. This is what a
  // lockstep step consumes: everything its inputs produced in earlier steps, and nothing else.
  std::vector<Ptr> TakeBefore(SimTime time)
    requires Stamped<Message>
  {
    return queue_.TakeBefore(time);
  }

  // The oldest message, waiting up to `timeout` for one; nullptr on timeout.
  Ptr WaitTake(std::chrono::nanoseconds timeout) {
    auto m = queue_.WaitTake(timeout);
    return m ? std::move(*m) : nullptr;
  }

  QueueStats stats() const {
    QueueStats s = queue_.stats();
    s.lost = core_->lost();
    return s;
  }
  int matched_writers() const { return core_->matched(); }
  const std::string& topic() const { return core_->topic(); }

 private:
  using Queue = detail::ReaderQueue<Ptr>;
  explicit Subscriber(SubscriberOptions<PubSubT> options)
      : options_(std::move(options)), queue_(options_.queue_capacity) {}

  void TakeAvailable(std::vector<typename Queue::Entry>& out) {
    // The listener can fire before Create() has stored the reader; the sample then waits in
    // the DDS history for the next take.
    detail::ReaderCore* core = live_.load();
    if (core == nullptr) return;
    eprosima::fastdds::dds::SampleInfo info;
    // A spare message is kept between takes: for big types, allocating (and zeroing) one per
    // attempt would cost more than the take itself.
    Ptr message = spares_.Get();
    while (core->native().take_next_sample(message.get(), &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      if (options_.validate) {
        if (Status v = options_.validate(*message); !v.ok()) {
          queue_.CountInvalid(v.reason());
          continue;
        }
      }
      const SimTime stamp = detail::StampOrZero(*message);
      out.push_back({stamp, detail::SequenceOf(info), std::move(message)});
      message = spares_.Get();
    }
    spares_.Put(std::move(message));
  }

  SubscriberOptions<PubSubT> options_;
  Queue queue_;
  detail::SparePool<Message> spares_;
  std::atomic<detail::ReaderCore*> live_{nullptr};
  std::unique_ptr<detail::ReaderCore> core_;  // reset first, so no callback outlives the queue
};

// Zero-copy reader for plain bounded types (voxel block batches): samples stay in the writer's
// shared pool and are read in place through loans. A Sample returns its loan when destroyed;
// every Sample must be gone before the subscriber is destroyed. The writer reuses pool slots
// cyclically without asking readers, so its depth must exceed the reader's queue capacity, and
// a consumer checks Sample::valid() after reading.
template <class PubSubT>
class LoanSubscriber {
 public:
  using Message = typename PubSubT::type;

  class Sample {
   public:
    Sample(Sample&&) noexcept = default;
    Sample& operator=(Sample&&) noexcept = default;
    ~Sample() {
      if (loan_) loan_->Return();
    }
    const Message& operator*() const { return loan_->data[0]; }
    const Message* operator->() const { return &loan_->data[0]; }
    // False if the writer has already reused the memory (the sample must then be ignored).
    bool valid() const { return loan_->reader->is_sample_valid(&loan_->data[0], &loan_->info[0]); }

   private:
    friend class LoanSubscriber;
    struct Loaned {
      eprosima::fastdds::dds::DataReader* reader = nullptr;
      std::atomic<int>* outstanding = nullptr;
      eprosima::fastdds::dds::LoanableSequence<Message> data;
      eprosima::fastdds::dds::SampleInfoSeq info;
      void Return() {
        reader->return_loan(data, info);
        outstanding->fetch_sub(1);
      }
    };
    explicit Sample(std::unique_ptr<Loaned> loan) : loan_(std::move(loan)) {}
    std::unique_ptr<Loaned> loan_;
  };

  static Result<std::unique_ptr<LoanSubscriber>> Create(Participant& participant,
                                                        std::string_view topic,
                                                        EndpointOptions endpoint = {},
                                                        size_t queue_capacity = 8) {
    std::unique_ptr<LoanSubscriber> s(new LoanSubscriber(queue_capacity));
    LoanSubscriber* raw = s.get();
    raw->queue_.set_take([raw](auto& out) { raw->TakeAvailable(out); }, std::string(topic));
    endpoint.depth = std::max<int32_t>(endpoint.depth, static_cast<int32_t>(queue_capacity) + 2);
    auto core = detail::ReaderCore::Create(participant, topic, std::make_unique<PubSubT>(), endpoint,
                                           static_cast<int32_t>(queue_capacity) + 2,
                                           [raw] { raw->queue_.OnData(); });
    if (!core.ok()) return Error{core.reason()};
    s->core_ = std::move(core).value();
    s->live_.store(s->core_.get());
    return s;
  }

  ~LoanSubscriber() {
    core_->native().set_listener(nullptr);
    live_.store(nullptr);
    queue_.Clear();
    if (outstanding_.load() != 0) {
      std::cerr << "glocal: LoanSubscriber on '" << core_->topic() << "' destroyed with "
                << outstanding_.load() << " samples still loaned" << std::endl;
      std::abort();
    }
    core_.reset();
  }

  std::vector<Sample> TakeAll() { return queue_.TakeAll(); }
  std::vector<Sample> TakeBefore(SimTime time)
    requires Stamped<Message>
  {
    return queue_.TakeBefore(time);
  }
  std::optional<Sample> WaitTake(std::chrono::nanoseconds timeout) { return queue_.WaitTake(timeout); }

  QueueStats stats() const {
    QueueStats s = queue_.stats();
    s.lost = core_->lost();
    return s;
  }
  int matched_writers() const { return core_->matched(); }

 private:
  using Queue = detail::ReaderQueue<Sample>;
  explicit LoanSubscriber(size_t capacity) : queue_(capacity) {}

  void TakeAvailable(std::vector<typename Queue::Entry>& out) {
    detail::ReaderCore* core = live_.load();
    if (core == nullptr) return;
    auto loan = spares_.Get();
    loan->reader = &core->native();
    loan->outstanding = &outstanding_;
    while (core->native().take(loan->data, loan->info, 1) == ReturnCode_t::RETCODE_OK) {
      outstanding_.fetch_add(1);
      if (!loan->info[0].valid_data) {
        loan->Return();
        continue;
      }
      const SimTime stamp = detail::StampOrZero(loan->data[0]);
      const int64_t sequence = detail::SequenceOf(loan->info[0]);
      out.push_back({stamp, sequence, Sample(std::move(loan))});
      loan = spares_.Get();
      loan->reader = &core->native();
      loan->outstanding = &outstanding_;
    }
    spares_.Put(std::move(loan));
  }

  std::atomic<int> outstanding_{0};
  Queue queue_;
  detail::SparePool<typename Sample::Loaned> spares_;
  std::atomic<detail::ReaderCore*> live_{nullptr};
  std::unique_ptr<detail::ReaderCore> core_;
};

}  // namespace glocal::transport

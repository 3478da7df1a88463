// Transport benchmark: latency and throughput of 0.1 / 1 / 4 MB voxel block
// batches over three paths, side by side in one run:
//   zero_copy     data-sharing with loans: the writer fills a sample in its
//   shared pool
//                 (Borrow + Write(loan)), the reader reads it in place
//                 (LoanSubscriber);
//   copy_shm      data-sharing off, shared-memory transport only: serialize
//   into the segment,
//                 deserialize into the reader's own message;
//   udp_loopback  data-sharing off, UDPv4 on 127.0.0.1 only.
//
// The pong side is a forked process, forked before the parent creates any DDS
// entity: every path then crosses a process boundary as it does between
// glocal's components. (With both sides in one process Fast DDS would take its
// intra-process shortcut and bypass the paths measured here.)
//
// BM_RoundTrip/<path>/<size>: ping writes a batch, pong echoes a batch of the
// same size (in zero
//   copy: a fresh loan carrying the sequence number). one_way_us = round trip /
//   2 (mean, p50, p99); bytes_per_second counts both directions.
// BM_Stream/<path>/<size>: ping writes batches back to back, pong answers each
// with a tiny Ack
//   and at most kStreamWindow batches are in flight; bytes_per_second is the
//   sustained rate.
//
// Producing a batch is the producer's work on any path and is not timed: the
// copying paths reuse one prebuilt message, the zero-copy path writes loans
// whose voxel arrays it does not refill. Readers read the header and the first
// and last voxel of each batch.

#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <numeric>
#include <optional>
#include <stop_token>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include "glocal/common/result.h"
#include "glocal/transport/participant.h"
#include "glocal/transport/publisher.h"
#include "glocal/transport/subscriber.h"
#include "glocal_bench/benchPubSubTypes.h"

#ifndef GLOCAL_BENCH_QOS_FILE
#error "GLOCAL_BENCH_QOS_FILE must be defined by the build"
#endif

namespace glocal::bench {
namespace {

namespace transport = glocal::transport;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

// Batches in flight in BM_Stream. Measured: with 3+ 4 MB batches in flight the
// copying paths collapse (copy_shm ~30 ms per batch at 4 in flight: the 32 MiB
// SHM segment runs out of buffers and reliability repairs by heartbeat/NACK;
// UDP overruns its 4 MiB socket buffer).
constexpr int kStreamWindow = 2;
constexpr int32_t kRoundTripDepth = 2; // one batch in flight, plus slack
constexpr int32_t kStreamDepth = kStreamWindow + 4;
constexpr int32_t kAckDepth = 32;
constexpr std::chrono::nanoseconds kTimeout = 5s;
constexpr std::chrono::nanoseconds kPoll = 100ms;

struct PathSpec {
  std::string name;
  std::string participant_profile;
  std::string endpoint_profile;
  bool zero_copy = false;
};

const std::array<PathSpec, 3> &Paths() {
  static const std::array<PathSpec, 3> kPaths = {{
      {"zero_copy", "glocal_loopback", "bench_data_sharing", true},
      {"copy_shm", "bench_shm_only", "bench_no_data_sharing", false},
      {"udp_loopback", "bench_udp_only", "bench_no_data_sharing", false},
  }};
  return kPaths;
}

std::string Topic(const PathSpec &path, std::string_view size,
                  std::string_view leg) {
  return "glocal_bench/" + path.name + "/" + std::string(size) + "/" +
         std::string(leg);
}

transport::EndpointOptions Options(const PathSpec &path, int32_t depth) {
  transport::EndpointOptions options;
  options.profile = path.endpoint_profile;
  options.depth = depth;
  options.lockstep = false;
  return options;
}

// glocal.xml (through the transport library) plus the benchmark's own profiles.
Status LoadProfiles() {
  if (Status s = transport::LoadQosProfiles(); !s.ok())
    return s;
  std::filesystem::path file = GLOCAL_BENCH_QOS_FILE;
  if (const char *env = std::getenv("GLOCAL_BENCH_QOS_FILE");
      env != nullptr && *env != '\0') {
    file = env;
  }
  if (eprosima::fastdds::dds::DomainParticipantFactory::get_instance()
          ->load_XML_profiles_file(file.string()) != ReturnCode_t::RETCODE_OK) {
    return Error{"Fast DDS could not load benchmark QoS profiles " +
                 file.string()};
  }
  return Status::Ok();
}

template <class T>
Status Assign(Result<std::unique_ptr<T>> result, std::unique_ptr<T> &out) {
  if (!result.ok())
    return Error{result.reason()};
  out = std::move(result).value();
  return Status::Ok();
}

// A batch reader that is either zero-copy (LoanSubscriber) or copying
// (Subscriber).
template <class PubSubT> class BatchReader {
public:
  using Message = typename PubSubT::type;

  static Result<std::unique_ptr<BatchReader>>
  Create(transport::Participant &participant, const std::string &topic,
         const PathSpec &path, int32_t depth) {
    std::unique_ptr<BatchReader> reader(new BatchReader());
    Status s;
    if (path.zero_copy) {
      s = Assign(transport::LoanSubscriber<PubSubT>::Create(
                     participant, topic, Options(path, depth),
                     static_cast<size_t>(depth)),
                 reader->loaned_);
    } else {
      transport::SubscriberOptions<PubSubT> options;
      options.endpoint = Options(path, depth);
      options.queue_capacity = static_cast<size_t>(depth);
      s = Assign(transport::Subscriber<PubSubT>::Create(participant, topic,
                                                        std::move(options)),
                 reader->copied_);
    }
    if (!s.ok())
      return Error{s.reason()};
    return reader;
  }

  // Calls read(message) on the next sample. False on timeout, or when a loaned
  // sample turns out to have been reused by the writer while it was read.
  template <class Read>
  bool WaitRead(std::chrono::nanoseconds timeout, Read &&read) {
    if (loaned_) {
      auto sample = loaned_->WaitTake(timeout);
      if (!sample)
        return false;
      read(**sample);
      return sample->valid();
    }
    std::unique_ptr<Message> message = copied_->WaitTake(timeout);
    if (!message)
      return false;
    read(*message);
    return true;
  }

  int matched() const {
    return loaned_ ? loaned_->matched_writers() : copied_->matched_writers();
  }

private:
  BatchReader() = default;
  std::unique_ptr<transport::LoanSubscriber<PubSubT>> loaned_;
  std::unique_ptr<transport::Subscriber<PubSubT>> copied_;
};

// A batch writer: zero-copy paths fill a loan, copying paths one prebuilt heap
// message.
template <class PubSubT> class BatchWriter {
public:
  using Message = typename PubSubT::type;

  static Result<std::unique_ptr<BatchWriter>>
  Create(transport::Participant &participant, const std::string &topic,
         const PathSpec &path, int32_t depth) {
    std::unique_ptr<BatchWriter> writer(new BatchWriter());
    writer->zero_copy_ = path.zero_copy;
    if (Status s = Assign(transport::Publisher<PubSubT>::Create(
                              participant, topic, Options(path, depth)),
                          writer->publisher_);
        !s.ok()) {
      return Error{s.reason()};
    }
    if (!path.zero_copy) {
      writer->message_ = std::make_unique<Message>();
      Fill(*writer->message_);
    }
    return writer;
  }

  // Writes a batch stamped with `seq`.
  Status Send(uint64_t seq) {
    if (!zero_copy_) {
      Stamp(*message_, seq);
      return publisher_->Write(*message_);
    }
    // The pool can be momentarily exhausted while readers still hold samples:
    // retry.
    const auto deadline = Clock::now() + kTimeout;
    for (;;) {
      auto loan = publisher_->Borrow();
      if (loan.ok()) {
        Stamp(**loan, seq);
        return publisher_->Write(std::move(*loan));
      }
      if (Clock::now() > deadline)
        return Error{loan.reason()};
      std::this_thread::yield();
    }
  }

  // Sends `received` back: copying paths write it as it is (a full copy on the
  // wire); the zero-copy path hands over a loan with the same header.
  Status Echo(const Message &received) {
    if (!zero_copy_)
      return publisher_->Write(received);
    return Send(received.seq());
  }

  int matched() const { return publisher_->matched_readers(); }

private:
  BatchWriter() = default;

  static void Fill(Message &m) {
    m.num_blocks(static_cast<uint32_t>(m.block_x().size()));
    for (size_t b = 0; b < m.block_x().size(); ++b) {
      m.block_x()[b] = static_cast<int32_t>(b);
      m.block_y()[b] = -static_cast<int32_t>(b);
      m.block_z()[b] = 1;
    }
    for (size_t v = 0; v < m.distance().size(); ++v) {
      m.distance()[v] = static_cast<float>(v % 4096) * 0.01f;
      m.weight()[v] = 1.0f;
    }
  }
  static void Stamp(Message &m, uint64_t seq) {
    m.seq(seq);
    m.stamp_ns(Clock::now().time_since_epoch().count());
    m.num_blocks(static_cast<uint32_t>(m.block_x().size()));
  }

  bool zero_copy_ = false;
  std::unique_ptr<transport::Publisher<PubSubT>> publisher_;
  std::unique_ptr<Message> message_;
};

// The benchmarked side of one (path, size) pair.
class PingChannel {
public:
  virtual ~PingChannel() = default;
  virtual bool Matched() const = 0;
  // One ping and its echo.
  virtual Status RoundTrip(std::chrono::nanoseconds timeout) = 0;
  // One streamed batch, after waiting until fewer than kStreamWindow are
  // unacknowledged.
  virtual Status StreamSend(std::chrono::nanoseconds timeout) = 0;
  // Waits until every streamed batch is acknowledged.
  virtual Status StreamDrain(std::chrono::nanoseconds timeout) = 0;
  virtual size_t bytes() const = 0;

  // Handshake once per channel, on first use (so --benchmark_filter skips the
  // others).
  Status EnsureReady() {
    if (!ready_.has_value())
      ready_ = Handshake(30s);
    return *ready_;
  }

private:
  // Until both legs of both benchmarks carry data (matching is per side: a
  // writer can have matched while the peer's writer has not matched us yet, and
  // VOLATILE samples sent before that are gone).
  Status Handshake(std::chrono::nanoseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (!Matched()) {
      if (Clock::now() > deadline)
        return Error{"endpoints did not match"};
      std::this_thread::sleep_for(10ms);
    }
    while (!RoundTrip(200ms).ok()) {
      if (Clock::now() > deadline)
        return Error{"no echo from the pong process"};
    }
    for (;;) {
      if (Status s = StreamSend(2s); !s.ok())
        return s;
      if (StreamDrain(2s).ok())
        return Status::Ok();
      if (Clock::now() > deadline)
        return Error{"no stream acknowledgment from the pong process"};
    }
  }

  std::optional<Status> ready_;
};

template <class PubSubT> class TypedPingChannel final : public PingChannel {
public:
  using Message = typename PubSubT::type;

  static Result<std::unique_ptr<PingChannel>>
  Create(transport::Participant &participant, const PathSpec &path,
         std::string_view size) {
    std::unique_ptr<TypedPingChannel> c(new TypedPingChannel());
    for (Status s :
         {Assign(BatchWriter<PubSubT>::Create(participant,
                                              Topic(path, size, "ping"), path,
                                              kRoundTripDepth),
                 c->ping_),
          Assign(BatchReader<PubSubT>::Create(participant,
                                              Topic(path, size, "pong"), path,
                                              kRoundTripDepth),
                 c->pong_),
          Assign(BatchWriter<PubSubT>::Create(participant,
                                              Topic(path, size, "stream"), path,
                                              kStreamDepth),
                 c->stream_),
          Assign(transport::Subscriber<glocal_bench::AckPubSubType>::Create(
                     participant, Topic(path, size, "ack"),
                     {.endpoint = Options(path, kAckDepth),
                     .queue_capacity = kAckDepth,
                     .validate = {}}),
                 c->acks_)}) {
      if (!s.ok())
        return Error{s.reason()};
    }
    return std::unique_ptr<PingChannel>(std::move(c));
  }

  bool Matched() const override {
    return ping_->matched() > 0 && pong_->matched() > 0 &&
           stream_->matched() > 0 && acks_->matched_writers() > 0;
  }

  Status RoundTrip(std::chrono::nanoseconds timeout) override {
    const uint64_t seq = ++ping_seq_;
    if (Status s = ping_->Send(seq); !s.ok())
      return s;
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      uint64_t echoed = 0;
      // Older echoes (from handshake retries) are skipped.
      const bool valid =
          pong_->WaitRead(deadline - Clock::now(), [&](const Message &m) {
            echoed = m.seq();
            benchmark::DoNotOptimize(m.distance()[0] + m.distance().back());
          });
      if (valid && echoed == seq)
        return Status::Ok();
      if (Clock::now() > deadline)
        return Error{"no echo of ping " + std::to_string(seq)};
    }
  }

  Status StreamSend(std::chrono::nanoseconds timeout) override {
    const auto deadline = Clock::now() + timeout;
    while (stream_seq_ - acked_ >= static_cast<uint64_t>(kStreamWindow)) {
      if (!TakeAck(deadline))
        return Error{"stream batch " + std::to_string(acked_ + 1) +
                     " not acknowledged"};
    }
    return stream_->Send(++stream_seq_);
  }

  Status StreamDrain(std::chrono::nanoseconds timeout) override {
    const auto deadline = Clock::now() + timeout;
    while (acked_ < stream_seq_) {
      if (!TakeAck(deadline))
        return Error{"stream not drained"};
    }
    return Status::Ok();
  }

  size_t bytes() const override { return Message::getMaxCdrSerializedSize(); }

private:
  TypedPingChannel() = default;

  bool TakeAck(Clock::time_point deadline) {
    auto ack = acks_->WaitTake(
        std::max<std::chrono::nanoseconds>(deadline - Clock::now(), 0ns));
    if (!ack)
      return false;
    acked_ = std::max(acked_, ack->seq());
    return true;
  }

  std::unique_ptr<BatchWriter<PubSubT>> ping_;
  std::unique_ptr<BatchReader<PubSubT>> pong_;
  std::unique_ptr<BatchWriter<PubSubT>> stream_;
  std::unique_ptr<transport::Subscriber<glocal_bench::AckPubSubType>> acks_;
  uint64_t ping_seq_ = 0;
  uint64_t stream_seq_ = 0;
  uint64_t acked_ = 0;
};

// The pong process's side of one (path, size) pair: echoes pings, acknowledges
// streamed batches.
class PongChannel {
public:
  virtual ~PongChannel() = default;
};

template <class PubSubT> class TypedPongChannel final : public PongChannel {
public:
  using Message = typename PubSubT::type;

  static Result<std::unique_ptr<PongChannel>>
  Create(transport::Participant &participant, const PathSpec &path,
         std::string_view size) {
    std::unique_ptr<TypedPongChannel> c(new TypedPongChannel());
    for (Status s :
         {Assign(BatchReader<PubSubT>::Create(participant,
                                              Topic(path, size, "ping"), path,
                                              kRoundTripDepth),
                 c->ping_),
          Assign(BatchWriter<PubSubT>::Create(participant,
                                              Topic(path, size, "pong"), path,
                                              kRoundTripDepth),
                 c->pong_),
          Assign(BatchReader<PubSubT>::Create(participant,
                                              Topic(path, size, "stream"), path,
                                              kStreamDepth),
                 c->stream_),
          Assign(transport::Publisher<glocal_bench::AckPubSubType>::Create(
                     participant, Topic(path, size, "ack"),
                     Options(path, kAckDepth)),
                 c->acks_)}) {
      if (!s.ok())
        return Error{s.reason()};
    }
    c->echo_thread_ = std::jthread(
        [raw = c.get()](std::stop_token stop) { raw->EchoLoop(stop); });
    c->ack_thread_ = std::jthread(
        [raw = c.get()](std::stop_token stop) { raw->AckLoop(stop); });
    return std::unique_ptr<PongChannel>(std::move(c));
  }

private:
  TypedPongChannel() = default;

  void EchoLoop(const std::stop_token &stop) {
    while (!stop.stop_requested()) {
      ping_->WaitRead(kPoll, [&](const Message &m) {
        benchmark::DoNotOptimize(m.distance()[0] + m.distance().back());
        if (Status s = pong_->Echo(m); !s.ok())
          std::cerr << "pong: " << s.reason() << std::endl;
      });
    }
  }

  void AckLoop(const std::stop_token &stop) {
    while (!stop.stop_requested()) {
      glocal_bench::Ack ack;
      if (!stream_->WaitRead(kPoll, [&](const Message &m) {
            ack.seq(m.seq());
            benchmark::DoNotOptimize(m.distance()[0] + m.distance().back());
          })) {
        continue;
      }
      if (Status s = acks_->Write(ack); !s.ok())
        std::cerr << "pong: " << s.reason() << std::endl;
    }
  }

  std::unique_ptr<BatchReader<PubSubT>> ping_;
  std::unique_ptr<BatchWriter<PubSubT>> pong_;
  std::unique_ptr<BatchReader<PubSubT>> stream_;
  std::unique_ptr<transport::Publisher<glocal_bench::AckPubSubType>> acks_;
  // Last: stopped and joined before the endpoints they use are destroyed.
  std::jthread echo_thread_;
  std::jthread ack_thread_;
};

// One participant per path, one channel per (path, size).
template <class Channel> struct Side {
  std::vector<std::unique_ptr<transport::Participant>> participants;
  std::vector<std::pair<std::string, std::unique_ptr<Channel>>>
      channels; // "<path>/<size>"

  ~Side() {
    channels.clear(); // endpoints before their participants
    participants.clear();
  }
};

template <class Channel, template <class> class Typed>
Result<std::unique_ptr<Side<Channel>>> CreateSide(std::string_view role) {
  if (Status s = LoadProfiles(); !s.ok())
    return Error{s.reason()};
  auto side = std::make_unique<Side<Channel>>();
  for (const PathSpec &path : Paths()) {
    auto participant = transport::Participant::Create(
        {.name = "bench_" + std::string(role) + "_" + path.name,
         .domain = -1,
         .profile = path.participant_profile});
    if (!participant.ok())
      return Error{participant.reason()};
    side->participants.push_back(std::move(participant).value());
    transport::Participant &p = *side->participants.back();
    auto add = [&](auto created, std::string_view size) -> Status {
      if (!created.ok())
        return Error{path.name + "/" + std::string(size) + ": " +
                     created.reason()};
      side->channels.emplace_back(path.name + "/" + std::string(size),
                                  std::move(created).value());
      return Status::Ok();
    };
    for (Status s :
         {add(Typed<glocal_bench::Batch100KPubSubType>::Create(p, path,
                                                               "0.1MB"),
              "0.1MB"),
          add(Typed<glocal_bench::Batch1MPubSubType>::Create(p, path, "1MB"),
              "1MB"),
          add(Typed<glocal_bench::Batch4MPubSubType>::Create(p, path, "4MB"),
              "4MB")}) {
      if (!s.ok())
        return Error{s.reason()};
    }
  }
  return side;
}

// The forked pong process: serves every channel until the parent closes
// `control_fd` (or dies).
int RunPong(int control_fd) {
  auto side = CreateSide<PongChannel, TypedPongChannel>("pong");
  if (!side.ok()) {
    std::cerr << "pong: " << side.reason() << std::endl;
    return 1;
  }
  char byte = 0;
  while (read(control_fd, &byte, 1) > 0) {
  }
  return 0; // `side` goes first: every entity deleted, /dev/shm left clean
}

void BM_RoundTrip(benchmark::State &state, PingChannel *channel) {
  if (Status s = channel->EnsureReady(); !s.ok()) {
    state.SkipWithError(s.reason().c_str());
    return;
  }
  std::vector<double> round_trip_us;
  round_trip_us.reserve(static_cast<size_t>(state.max_iterations));
  for (auto _ : state) {
    const auto start = Clock::now();
    if (Status s = channel->RoundTrip(kTimeout); !s.ok()) {
      state.SkipWithError(s.reason().c_str());
      break;
    }
    round_trip_us.push_back(
        std::chrono::duration<double, std::micro>(Clock::now() - start)
            .count());
  }
  if (round_trip_us.empty())
    return;
  std::sort(round_trip_us.begin(), round_trip_us.end());
  const double n = static_cast<double>(round_trip_us.size());
  const auto at = [&](double q) {
    return round_trip_us[std::min(round_trip_us.size() - 1,
                                  static_cast<size_t>(q * n))];
  };
  state.SetBytesProcessed(state.iterations() * 2 *
                          static_cast<int64_t>(channel->bytes()));
  state.counters["one_way_us"] =
      std::accumulate(round_trip_us.begin(), round_trip_us.end(), 0.0) / n /
      2.0;
  state.counters["one_way_p50_us"] = at(0.5) / 2.0;
  state.counters["one_way_p99_us"] = at(0.99) / 2.0;
}

void BM_Stream(benchmark::State &state, PingChannel *channel) {
  if (Status s = channel->EnsureReady(); !s.ok()) {
    state.SkipWithError(s.reason().c_str());
    return;
  }
  benchmark::IterationCount done = 0;
  for (auto _ : state) {
    Status s = channel->StreamSend(kTimeout);
    // The last batches' acknowledgments are part of the timed run.
    if (s.ok() && ++done == state.max_iterations)
      s = channel->StreamDrain(kTimeout);
    if (!s.ok()) {
      state.SkipWithError(s.reason().c_str());
      break;
    }
  }
  state.SetBytesProcessed(state.iterations() *
                          static_cast<int64_t>(channel->bytes()));
  state.counters["batches_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

int RunPing() {
  auto side = CreateSide<PingChannel, TypedPingChannel>("ping");
  if (!side.ok()) {
    std::cerr << "bench_transport: " << side.reason() << std::endl;
    return 1;
  }
  for (const char *kind : {"BM_RoundTrip", "BM_Stream"}) {
    // Sizes outer, paths inner, so the three paths of one size print next to
    // each other.
    for (std::string_view size : {"0.1MB", "1MB", "4MB"}) {
      for (const PathSpec &path : Paths()) {
        const std::string key = path.name + "/" + std::string(size);
        auto it =
            std::find_if((*side)->channels.begin(), (*side)->channels.end(),
                         [&](const auto &c) { return c.first == key; });
        PingChannel *channel = it->second.get();
        const std::string bench_name = std::string(kind) + "/" + key;
        auto *b = std::string_view(kind) == "BM_RoundTrip"
                      ? benchmark::RegisterBenchmark(bench_name.c_str(),
                                                     BM_RoundTrip, channel)
                      : benchmark::RegisterBenchmark(bench_name.c_str(),
                                                     BM_Stream, channel);
        b->UseRealTime()->MinTime(0.5)->Unit(benchmark::kMicrosecond);
      }
    }
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

} // namespace
} // namespace glocal::bench

int main(int argc, char **argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv))
    return 1;
  // Fork before any DDS entity exists: the child starts from a clean Fast DDS
  // state.
  int control[2];
  if (pipe(control) != 0) {
    std::perror("pipe");
    return 1;
  }
  const pid_t pong = fork();
  if (pong < 0) {
    std::perror("fork");
    return 1;
  }
  if (pong == 0) {
    close(control[1]);
    const int rc = glocal::bench::RunPong(control[0]);
    std::cout.flush();
    _exit(rc);
  }
  close(control[0]);
  const int rc = glocal::bench::RunPing();
  close(control[1]); // the pong process's signal to clean up and exit
  int status = 0;
  waitpid(pong, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::cerr << "bench_transport: pong process failed (status " << status
              << ")" << std::endl;
    return rc != 0 ? rc : 1;
  }
  return rc;
}

// A 4 MB TsdfBlockBatch crosses from a forked writer process to this (reader)
// process by zero-copy data-sharing, and both processes leave /dev/shm as they
// found it.
//
// Why the check proves zero-copy: the writer process (child) fills a sample it
// borrowed from its DataWriter (Borrow/Write(loan)); the reader takes it with a
// loan (LoanSubscriber) and checks that the sample's address lies inside its
// own mapping of a /dev/shm/fast_datasharing_* file whose GUID prefix carries
// the child's pid, i.e. the child writer's pool. A copying path (SHM or UDP
// transport) hands out a sample in the reader's private history, never inside
// the writer's pool. A successful loan alone proves nothing: Fast DDS 2.9 also
// lends plain samples with data-sharing OFF (from a private pool); with
// glocal_stream's data-sharing set to OFF this test fails on the address check,
// not on the loan.

#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "glocal/transport/participant.h"
#include "glocal/transport/publisher.h"
#include "glocal/transport/shutdown.h"
#include "glocal/transport/subscriber.h"
#include "glocal_msgs/commonPubSubTypes.h"
#include "glocal_msgs/mappingPubSubTypes.h"

namespace glocal::transport {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using BatchType = glocal_msgs::mapping::TsdfBlockBatchPubSubType;
using ControlType = glocal_msgs::common::HeaderPubSubType;

constexpr char kBatchTopic[] = "glocal_test/zero_copy/batch";
constexpr char kControlTopic[] = "glocal_test/zero_copy/control";
constexpr uint64_t kReady = 1; // control seq: the reader has matched the writer
constexpr uint64_t kDone =
    2; // control seq: the reader is finished with the sample
constexpr uint64_t kBatchSeq = 77;
constexpr uint32_t kBlocks = glocal_msgs::mapping::kMaxBlocksPerBatch;
constexpr size_t kVoxels = 524288;
constexpr auto kTimeout = 30s;

// Child exit codes.
constexpr int kChildOk = 0;
constexpr int kChildSetupFailed = 10;
constexpr int kChildNoReady = 11;
constexpr int kChildLoanFailed = 12;
constexpr int kChildWriteFailed = 13;
constexpr int kChildNoDone = 14;

float DistanceAt(size_t v) {
  return static_cast<float>(v % 8191) * 0.25f - 1000.0f;
}
float WeightAt(size_t v) { return static_cast<float>(v % 97) + 0.5f; }

std::set<std::string> ShmEntries() {
  std::set<std::string> names;
  for (const auto &e : std::filesystem::directory_iterator("/dev/shm")) {
    names.insert(e.path().filename().string());
  }
  return names;
}

// The /dev/shm files process `pid` has mapped, with their address ranges.
struct Mapping {
  uintptr_t begin = 0;
  uintptr_t end = 0;
  std::string file;
};
std::vector<Mapping> ShmMappings(const std::string &pid) {
  std::vector<Mapping> out;
  std::ifstream maps("/proc/" + pid + "/maps");
  std::string line;
  while (std::getline(maps, line)) {
    const auto at = line.find("/dev/shm/");
    if (at == std::string::npos)
      continue;
    Mapping m;
    std::istringstream range(line.substr(0, line.find(' ')));
    std::string begin, end;
    std::getline(range, begin, '-');
    std::getline(range, end);
    m.begin = std::stoull(begin, nullptr, 16);
    m.end = std::stoull(end, nullptr, 16);
    m.file = line.substr(at + 9);
    if (const auto deleted = m.file.find(" (deleted)");
        deleted != std::string::npos) {
      m.file.resize(deleted);
    }
    out.push_back(m);
  }
  return out;
}

// Shared-memory transport port files of `domain` (RTPS ports 7400 + 250 *
// domain + 0..249).
bool IsPortFileOfDomain(const std::string &name, int domain) {
  constexpr std::string_view kPort = "fastrtps_port";
  std::string_view rest(name);
  if (rest.starts_with("sem."))
    rest.remove_prefix(4);
  if (!rest.starts_with(kPort))
    return false;
  rest.remove_prefix(kPort.size());
  const int port = std::atoi(std::string(rest).c_str());
  const int base = 7400 + 250 * domain;
  return port >= base && port < base + 250;
}

// The writer process: borrows a sample, fills it, writes it once the reader
// says it is ready, and keeps the writer (and so the pool the reader reads
// from) alive until the reader is done.
int RunWriter() {
  auto participant = Participant::Create(
      {.name = "zero_copy_writer", .domain = -1, .profile = "glocal_loopback"});
  if (!participant.ok()) {
    std::cerr << "writer: " << participant.reason() << std::endl;
    return kChildSetupFailed;
  }
  int rc = kChildOk;
  {
    auto writer = Publisher<BatchType>::Create(**participant, kBatchTopic,
                                               {.profile = "glocal_stream",
                                                .depth = 2,
                                                .max_instances = 1,
                                                .lockstep = false,
                                                .write_timeout = 5000ms});
    auto control =
        Subscriber<ControlType>::Create(**participant, kControlTopic,
                                        {.endpoint = {.profile = "glocal_state",
                                                      .depth = 1,
                                                      .max_instances = 1,
                                                      .lockstep = false,
                                                      .write_timeout = 5000ms},
                                         .queue_capacity = 4,
                                         .validate = {}});
    if (!writer.ok() || !control.ok()) {
      std::cerr << "writer: " << writer.reason() << control.reason()
                << std::endl;
      return kChildSetupFailed;
    }
    // Wait for the reader's READY (it has matched our writer) and for our
    // writer's match.
    const auto deadline = Clock::now() + kTimeout;
    bool ready = false;
    while (!ready || (*writer)->matched_readers() < 1) {
      if (Clock::now() > deadline)
        return kChildNoReady;
      if (auto m = (*control)->WaitTake(50ms); m && m->seq() == kReady)
        ready = true;
    }
    {
      auto loan = (*writer)->Borrow();
      if (!loan.ok()) {
        std::cerr << "writer: " << loan.reason() << std::endl;
        rc = kChildLoanFailed;
      } else {
        glocal_msgs::mapping::TsdfBlockBatch &batch = **loan;
        batch.header().seq(kBatchSeq);
        batch.map_id(3);
        batch.kind(glocal_msgs::mapping::BATCH_UPDATE);
        batch.voxel_size_m(0.1f);
        batch.num_blocks(kBlocks);
        for (uint32_t b = 0; b < kBlocks; ++b) {
          batch.block_x()[b] = static_cast<int32_t>(b);
          batch.block_y()[b] = -static_cast<int32_t>(b);
          batch.block_z()[b] = static_cast<int32_t>(2 * b);
        }
        for (size_t v = 0; v < kVoxels; ++v) {
          batch.distance()[v] = DistanceAt(v);
          batch.weight()[v] = WeightAt(v);
        }
        if (Status s = (*writer)->Write(std::move(*loan)); !s.ok()) {
          std::cerr << "writer: " << s.reason() << std::endl;
          rc = kChildWriteFailed;
        }
      }
    }
    if (rc == kChildOk) {
      bool done = false;
      while (!done) {
        if (Clock::now() > deadline) {
          rc = kChildNoDone;
          break;
        }
        if (auto m = (*control)->WaitTake(50ms); m && m->seq() == kDone)
          done = true;
      }
    }
  } // endpoints, then the participant: every entity deleted, /dev/shm left
    // clean
  participant->reset();
  return rc;
}

TEST(ZeroCopyTest, FourMegabyteBatchCrossesProcessesInPlace) {
  const std::set<std::string> before = ShmEntries();
  const int domain = DomainFromEnvironment();

  // Fork before this process creates any DDS entity.
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0)
    _exit(RunWriter());

  std::set<std::string> ours; // /dev/shm files this test's processes use
  {
    auto participant = Participant::Create({.name = "zero_copy_reader",
                                            .domain = -1,
                                            .profile = "glocal_loopback"});
    ASSERT_TRUE(participant.ok()) << participant.reason();
    {
      auto reader =
          LoanSubscriber<BatchType>::Create(**participant, kBatchTopic,
                                            {.profile = "glocal_stream",
                                             .depth = 2,
                                             .max_instances = 1,
                                             .lockstep = false,
                                             .write_timeout = 5000ms},
                                            2);
      auto control =
          Publisher<ControlType>::Create(**participant, kControlTopic,
                                         {.profile = "glocal_state",
                                          .depth = 1,
                                          .max_instances = 1,
                                          .lockstep = false,
                                          .write_timeout = 5000ms});
      ASSERT_TRUE(reader.ok()) << reader.reason();
      ASSERT_TRUE(control.ok()) << control.reason();

      const auto deadline = Clock::now() + kTimeout;
      while ((*reader)->matched_writers() < 1 && Clock::now() < deadline) {
        std::this_thread::sleep_for(10ms);
      }
      ASSERT_GE((*reader)->matched_writers(), 1)
          << "the writer process never matched";
      glocal_msgs::common::Header ready;
      ready.seq(kReady);
      ASSERT_TRUE((*control)->Write(ready).ok());

      {
        auto sample = (*reader)->WaitTake(kTimeout);
        ASSERT_TRUE(sample.has_value()) << "no batch from the writer process";
        const glocal_msgs::mapping::TsdfBlockBatch &batch = **sample;

        // Zero-copy: the sample lies in our mapping of the child writer's
        // data-sharing pool.
        const auto address = reinterpret_cast<uintptr_t>(&batch);
        std::set<std::string> child_pools;
        for (const auto &f : DataSharingFilesOf({child}))
          child_pools.insert(f.filename().string());
        std::string containing;
        for (const Mapping &m : ShmMappings("self")) {
          if (address >= m.begin && address + sizeof(batch) <= m.end)
            containing = m.file;
        }
        EXPECT_TRUE(containing.starts_with("fast_datasharing_") &&
                    child_pools.count(containing) == 1)
            << "sample at 0x" << std::hex << address
            << " is not inside the writer process's "
            << "data-sharing pool (mapping: '" << containing << "')";

        EXPECT_EQ(batch.header().seq(), kBatchSeq);
        EXPECT_EQ(batch.map_id(), 3u);
        EXPECT_EQ(batch.num_blocks(), kBlocks);
        EXPECT_FLOAT_EQ(batch.voxel_size_m(), 0.1f);
        for (uint32_t b = 0; b < kBlocks; ++b) {
          ASSERT_EQ(batch.block_x()[b], static_cast<int32_t>(b));
          ASSERT_EQ(batch.block_y()[b], -static_cast<int32_t>(b));
          ASSERT_EQ(batch.block_z()[b], static_cast<int32_t>(2 * b));
        }
        size_t wrong_distance = 0;
        size_t wrong_weight = 0;
        for (size_t v = 0; v < kVoxels; ++v) {
          wrong_distance += batch.distance()[v] != DistanceAt(v);
          wrong_weight += batch.weight()[v] != WeightAt(v);
        }
        EXPECT_EQ(wrong_distance, 0u) << "of " << kVoxels << " distance values";
        EXPECT_EQ(wrong_weight, 0u) << "of " << kVoxels << " weight values";
        // Checked after reading: the writer had not reused the memory while we
        // read it.
        EXPECT_TRUE(sample->valid());

        // Both processes are alive: record every /dev/shm file they map.
        for (const std::string &pid :
             {std::string("self"), std::to_string(child)}) {
          for (const Mapping &m : ShmMappings(pid))
            ours.insert(m.file);
        }
      } // the loan goes back before the writer is told it may go

      glocal_msgs::common::Header done;
      done.seq(kDone);
      ASSERT_TRUE((*control)->Write(done).ok());
      // Deleting the writer before the writer process has acknowledged DONE
      // could lose it (seen on a loaded machine: the writer waited out its
      // deadline).
      ASSERT_TRUE((*control)->WaitForAcknowledgments(kTimeout).ok())
          << "the writer process never acknowledged DONE";
    }
  } // reader participant destroyed

  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status)) << "writer process status " << status;
  EXPECT_EQ(WEXITSTATUS(status), kChildOk)
      << "writer process failed (see its stderr; 12: the loan failed)";

  // Nothing the two processes created may remain: their mapped segments and
  // pools (and the segments' _el lock files), their data-sharing pools by pid,
  // and the SHM transport ports of this test's own domain. Entries that existed
  // before the test started are not ours.
  for (const std::string &f : std::set<std::string>(ours))
    ours.insert(f + "_el");
  std::set<std::string> leftovers;
  for (const std::string &name : ShmEntries()) {
    if (before.count(name) != 0)
      continue;
    if (ours.count(name) != 0 || IsPortFileOfDomain(name, domain))
      leftovers.insert(name);
  }
  for (const auto &f : DataSharingFilesOf({getpid(), child})) {
    if (before.count(f.filename().string()) == 0)
      leftovers.insert(f.filename().string());
  }
  EXPECT_TRUE(leftovers.empty()) << [&] {
    std::string list;
    for (const std::string &name : leftovers)
      list += " " + name;
    return "left in /dev/shm:" + list;
  }();
}

} // namespace
} // namespace glocal::transport

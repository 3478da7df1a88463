// Persistence of the global map: bit-exact round trips, corruption and truncation reports,
// leftover temporaries, repeated ids, a fixed encoding, and a writer killed mid-write.

#include "glocal/submaps/persistence.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <numbers>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "glocal/common/random.h"
#include "test_support.h"

namespace glocal::submaps {
namespace {

namespace fs = std::filesystem;

// The reason names `part` (shows the whole reason when it does not).
::testing::AssertionResult Names(const std::string& reason, const std::string& part) {
  if (reason.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "\"" << reason << "\" does not contain \"" << part << "\"";
}

bool SameBits(double a, double b) {
  return std::bit_cast<uint64_t>(a) == std::bit_cast<uint64_t>(b);
}

void ExpectSamePose(const Pose4Dof& a, const Pose4Dof& b, const std::string& what) {
  for (int k = 0; k < 3; ++k) {
    EXPECT_TRUE(SameBits(a.position()[k], b.position()[k])) << what << " axis " << k;
  }
  EXPECT_TRUE(SameBits(a.yaw(), b.yaw())) << what << " yaw " << a.yaw() << " vs " << b.yaw();
}

// Every field, pose and voxel equal bit for bit.
void ExpectSameSubmap(const voxel::Submap& a, const voxel::Submap& b) {
  const std::string what = "submap " + std::to_string(a.id);
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.start.nanoseconds(), b.start.nanoseconds()) << what;
  EXPECT_EQ(a.end.nanoseconds(), b.end.nanoseconds()) << what;
  ExpectSamePose(a.T_O_M, b.T_O_M, what + " T_O_M");
  ASSERT_EQ(a.scan_stamps.size(), b.scan_stamps.size()) << what;
  ASSERT_EQ(a.T_O_S.size(), b.T_O_S.size()) << what;
  for (size_t i = 0; i < a.scan_stamps.size(); ++i) {
    EXPECT_EQ(a.scan_stamps[i].nanoseconds(), b.scan_stamps[i].nanoseconds()) << what;
    EXPECT_EQ(
        std::memcmp(a.T_O_S[i].matrix().data(), b.T_O_S[i].matrix().data(), 16 * sizeof(double)), 0)
        << what << " scan " << i;
  }
  EXPECT_TRUE(SameBits(a.tsdf.config().voxel_size_m, b.tsdf.config().voxel_size_m)) << what;
  EXPECT_EQ(a.tsdf.config().voxels_per_side, b.tsdf.config().voxels_per_side) << what;
  const std::vector<voxel::BlockIndex> blocks = a.tsdf.SortedBlocks();
  ASSERT_EQ(blocks, b.tsdf.SortedBlocks()) << what;
  for (const voxel::BlockIndex& index : blocks) {
    const voxel::TsdfBlock& x = *a.tsdf.Find(index);
    const voxel::TsdfBlock& y = *b.tsdf.Find(index);
    EXPECT_EQ(x.used, y.used) << what;
    ASSERT_EQ(x.size(), y.size());
    for (size_t i = 0; i < x.size(); ++i) {
      ASSERT_EQ(x.voxels()[i], y.voxels()[i])
          << what << " block " << index.transpose() << " #" << i;
    }
  }
}

// A hand-made submap: 2 scans, 1 block of 2^3 voxels, 3 of them stored.
voxel::Submap TinySubmap() {
  voxel::LayerConfig config;
  config.voxel_size_m = 0.25;
  config.voxels_per_side = 2;
  voxel::Submap s{
      7,
      SimTime::FromNanoseconds(1'500'000'000),
      SimTime::FromNanoseconds(1'700'000'000),
      Pose4Dof(Vector3(1.25, -2.5, 0.75), 0.5),
      {SimTime::FromNanoseconds(1'500'000'000), SimTime::FromNanoseconds(1'700'000'000)},
      {},
      voxel::TsdfLayer(config)};
  Transform first = Transform::Identity();
  first.translation() = Vector3(0.5, 0.25, 1.0);
  Transform second = Transform::Identity();
  // 90 degrees about z, written out so the bytes do not depend on libm's sin/cos.
  second.linear() << 0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0;
  second.translation() = Vector3(1.0, 2.0, 3.0);
  s.T_O_S = {first, second};
  voxel::TsdfBlock& block = s.tsdf.Allocate(voxel::BlockIndex(-1, 0, 2));
  block.at(0) = {-3 * voxel::kWeightScale * 1000, 3 * voxel::kWeightScale, 3};
  block.at(5) = {12345, voxel::kWeightScale, 1};
  block.at(7) = {0, 512, 1};
  block.used = 3;
  return s;
}

// Byte offsets of the tiny submap's fields (persistence.h: header 24, id, stamps, T_O_M, scans).
constexpr size_t kIdOffset = 24;
constexpr size_t kScanCountOffset = 76;
constexpr size_t kFirstRotationOffset = 80 + 8 + 24;
constexpr size_t kVoxelsPerSideOffset = 80 + 2 * 104 + 8;
constexpr size_t kBlockCountOffset = kVoxelsPerSideOffset + 4;
constexpr size_t kBlockIndexOffset = kBlockCountOffset + 4;
constexpr size_t kUsedOffset = kBlockIndexOffset + 12;
constexpr size_t kTinySubmapBytes = kUsedOffset + 4 + 1 + 3 * 16 + 4;

uint32_t GetU32(const std::vector<uint8_t>& b, size_t at) {
  return b[at] | b[at + 1] << 8 | b[at + 2] << 16 | static_cast<uint32_t>(b[at + 3]) << 24;
}
void PutU32(std::vector<uint8_t>& b, size_t at, uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<uint8_t>(v >> (8 * i));
}
void PutU64(std::vector<uint8_t>& b, size_t at, uint64_t v) {
  for (int i = 0; i < 8; ++i) b[at + i] = static_cast<uint8_t>(v >> (8 * i));
}

// Makes edited bytes a well-formed file again: size, header CRC and trailing CRC.
void Reseal(std::vector<uint8_t>& b) {
  PutU64(b, 12, b.size());
  PutU32(b, 20, Crc32(std::span<const uint8_t>(b.data(), 20)));
  PutU32(b, b.size() - 4, Crc32(std::span<const uint8_t>(b.data(), b.size() - 4)));
}

std::vector<uint8_t> ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}
void WriteBytes(const fs::path& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}

PoseGraphState HandMadeGraph(uint64_t version) {
  PoseGraphState state;
  state.version = version;
  Rng rng(version, "submaps/test/persistence");
  for (uint32_t id : {0u, 1u, 2u, 5u}) {
    PoseGraphState::Node node;
    node.id = id;
    node.T_O_M_odometry = Pose4Dof(Vector3(rng.Normal(0, 30), rng.Normal(0, 30), rng.Normal(0, 3)),
                                   rng.Uniform(-4.0, 4.0));
    node.T_I_M = Pose4Dof(Vector3(-0.0, std::numeric_limits<double>::denorm_min(), 1e300),
                          -std::numbers::pi);
    state.nodes.push_back(node);
  }
  RelativePoseEdge edge;
  edge.id_a = 5;
  edge.id_b = 1;
  edge.T_a_b = Pose4Dof(Vector3(rng.Normal(0, 1), rng.Normal(0, 1), rng.Normal(0, 1)), 3.1);
  for (int k = 0; k < 16; ++k) edge.information(k / 4, k % 4) = rng.Normal(0, 100);
  state.loop_closures.push_back(edge);
  edge.id_a = 0;
  edge.id_b = 2;
  edge.information = Eigen::Vector4d(100, 100, 200, 200).asDiagonal();
  state.loop_closures.push_back(edge);
  state.loop_closures_optimized = 1;
  state.nodes_optimized = 3;
  LoopClosureInput waiting;
  waiting.stamp_a = SimTime::FromNanoseconds(-5);
  waiting.stamp_b = SimTime::FromNanoseconds(123456789012);
  waiting.T_Ba_Bb = Pose4Dof(Vector3(rng.Normal(0, 1), -0.0, 1e-300), -3.0);
  for (int k = 0; k < 16; ++k) waiting.information(k / 4, k % 4) = rng.Normal(0, 100);
  waiting.T_B_S = Transform(Eigen::AngleAxisd(rng.Uniform(-3.0, 3.0), Eigen::Vector3d(1, 2, 3).normalized()));
  waiting.T_B_S.translation() = Vector3(0.1, -0.2, rng.Normal(0, 1));
  waiting.received = SimTime::FromNanoseconds(123456789013);
  state.waiting_closures.push_back(waiting);
  return state;
}

void ExpectSameGraph(const PoseGraphState& a, const PoseGraphState& b) {
  EXPECT_EQ(a.version, b.version);
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  for (size_t i = 0; i < a.nodes.size(); ++i) {
    EXPECT_EQ(a.nodes[i].id, b.nodes[i].id);
    ExpectSamePose(a.nodes[i].T_O_M_odometry, b.nodes[i].T_O_M_odometry, "odometry");
    ExpectSamePose(a.nodes[i].T_I_M, b.nodes[i].T_I_M, "estimate");
  }
  ASSERT_EQ(a.loop_closures.size(), b.loop_closures.size());
  for (size_t i = 0; i < a.loop_closures.size(); ++i) {
    EXPECT_EQ(a.loop_closures[i].id_a, b.loop_closures[i].id_a);
    EXPECT_EQ(a.loop_closures[i].id_b, b.loop_closures[i].id_b);
    ExpectSamePose(a.loop_closures[i].T_a_b, b.loop_closures[i].T_a_b, "loop closure");
    EXPECT_EQ(std::memcmp(a.loop_closures[i].information.data(),
                          b.loop_closures[i].information.data(), 16 * sizeof(double)),
              0);
  }
  EXPECT_EQ(a.loop_closures_optimized, b.loop_closures_optimized);
  EXPECT_EQ(a.nodes_optimized, b.nodes_optimized);
  ASSERT_EQ(a.waiting_closures.size(), b.waiting_closures.size());
  for (size_t i = 0; i < a.waiting_closures.size(); ++i) {
    const LoopClosureInput& x = a.waiting_closures[i];
    const LoopClosureInput& y = b.waiting_closures[i];
    EXPECT_EQ(x.stamp_a, y.stamp_a);
    EXPECT_EQ(x.stamp_b, y.stamp_b);
    EXPECT_EQ(x.received, y.received);
    ExpectSamePose(x.T_Ba_Bb, y.T_Ba_Bb, "waiting closure");
    EXPECT_EQ(std::memcmp(x.information.data(), y.information.data(), 16 * sizeof(double)), 0);
    EXPECT_EQ(std::memcmp(x.T_B_S.matrix().data(), y.T_B_S.matrix().data(), 16 * sizeof(double)),
              0);
  }
}

// The first 30 s of the maze flight (5 submaps): cheaper to compute than the full 60 s for the
// tests that do not need all of it (ctest runs every test in its own process).
const std::vector<ProcessedSubmap>& ShortFlight() { return test::MazeSubmaps(30.0); }

// The smallest of those submaps (cheapest to corrupt and reload many times).
const voxel::Submap& SmallMazeSubmap() {
  const std::vector<ProcessedSubmap>& maze = ShortFlight();
  const ProcessedSubmap* smallest = &maze.front();
  for (const ProcessedSubmap& s : maze) {
    if (s.submap.tsdf.num_blocks() < smallest->submap.tsdf.num_blocks()) smallest = &s;
  }
  return smallest->submap;
}

class PersistenceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("glocal_persistence_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  SubmapStore OpenStore() {
    Result<SubmapStore> store = SubmapStore::Open(dir_);
    if (!store.ok()) ADD_FAILURE() << store.reason();
    return std::move(store).value();
  }

  fs::path dir_;
};

TEST(PersistenceCodec, Crc32IsZlibsIsoHdlc) {
  const std::string check = "123456789";
  EXPECT_EQ(
      Crc32(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(check.data()), check.size())),
      0xCBF43926u);
}

TEST_F(PersistenceTest, MazeSubmapsRoundTripBitExact) {
  const std::vector<ProcessedSubmap>& maze = test::MazeSubmaps();
  ASSERT_GE(maze.size(), 9u);
  {
    SubmapStore store = OpenStore();
    EXPECT_TRUE(fs::is_directory(dir_));
    for (const ProcessedSubmap& s : maze) ASSERT_TRUE(store.WriteSubmap(s.submap).ok());
    EXPECT_TRUE(fs::exists(dir_ / "submap_000003.bin"));
  }
  // A restarted process: a new store on the same directory.
  SubmapStore store = OpenStore();
  EXPECT_TRUE(store.removed_temporaries().empty());
  Result<std::vector<voxel::Submap>> loaded = store.LoadSubmaps();
  ASSERT_TRUE(loaded.ok()) << loaded.reason();
  ASSERT_EQ(loaded->size(), maze.size());
  for (size_t i = 0; i < maze.size(); ++i) ExpectSameSubmap(maze[i].submap, (*loaded)[i]);
  // Same input, same bytes.
  Result<std::vector<uint8_t>> again = EncodeSubmap((*loaded)[4]);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(*again, ReadBytes(dir_ / "submap_000004.bin"));
}

TEST_F(PersistenceTest, PoseGraphRoundTripBitExactAndReplaced) {
  SubmapStore store = OpenStore();
  Result<std::optional<PoseGraphState>> none = store.LoadPoseGraph();
  ASSERT_TRUE(none.ok()) << none.reason();
  EXPECT_FALSE(none->has_value());

  const PoseGraphState first = HandMadeGraph(3);
  ASSERT_TRUE(store.WritePoseGraph(first).ok());
  Result<std::optional<PoseGraphState>> loaded = store.LoadPoseGraph();
  ASSERT_TRUE(loaded.ok()) << loaded.reason();
  ASSERT_TRUE(loaded->has_value());
  ExpectSameGraph(first, **loaded);

  const PoseGraphState second = HandMadeGraph(4);
  ASSERT_TRUE(store.WritePoseGraph(second).ok());
  loaded = store.LoadPoseGraph();
  ASSERT_TRUE(loaded.ok() && loaded->has_value());
  ExpectSameGraph(second, **loaded);

  // An empty graph is a graph too.
  ASSERT_TRUE(store.WritePoseGraph(PoseGraphState{}).ok());
  loaded = store.LoadPoseGraph();
  ASSERT_TRUE(loaded.ok() && loaded->has_value());
  EXPECT_TRUE((*loaded)->nodes.empty());
}

TEST(PersistenceCodec, WrappedYawsRoundTripBitExact) {
  // Pose4Dof wraps its yaw on construction; a stored yaw must come back unchanged.
  Rng rng(11, "submaps/test/yaw");
  for (int i = 0; i < 20000; ++i) {
    PoseGraphState state;
    state.nodes.push_back({0, Pose4Dof(Vector3::Zero(), rng.Uniform(-10.0, 10.0)),
                           Pose4Dof(Vector3::Zero(), rng.Uniform(-3.2, 3.2))});
    Result<std::vector<uint8_t>> bytes = EncodePoseGraph(state);
    ASSERT_TRUE(bytes.ok());
    Result<PoseGraphState> back = DecodePoseGraph(*bytes, "memory");
    ASSERT_TRUE(back.ok()) << back.reason();
    ASSERT_TRUE(SameBits(back->nodes[0].T_O_M_odometry.yaw(), state.nodes[0].T_O_M_odometry.yaw()));
    ASSERT_TRUE(SameBits(back->nodes[0].T_I_M.yaw(), state.nodes[0].T_I_M.yaw()));
  }
}

TEST_F(PersistenceTest, FlippedByteAnywhereIsAChecksumError) {
  {
    SubmapStore store = OpenStore();
    ASSERT_TRUE(store.WriteSubmap(SmallMazeSubmap()).ok());
    ASSERT_TRUE(store.WritePoseGraph(HandMadeGraph(1)).ok());
  }
  const SubmapStore store = OpenStore();
  const fs::path submap_file = dir_ / SubmapStore::SubmapFileName(SmallMazeSubmap().id);
  const fs::path graph_file = dir_ / SubmapStore::kPoseGraphFileName;

  auto flip_and_check = [](const fs::path& file, size_t size, const auto& load) {
    std::vector<size_t> positions;
    for (size_t p = 0; p < 32; ++p) positions.push_back(p);  // the header and after
    for (size_t p = 32; p < size; p += size / 150 + 1) positions.push_back(p);
    for (size_t p = size - 8; p < size; ++p) positions.push_back(p);  // the trailing checksum
    for (size_t p : positions) {
      for (uint8_t mask : {uint8_t{0x01}, uint8_t{0x80}}) {
        std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
        f.seekg(static_cast<std::streamoff>(p));
        const char original = static_cast<char>(f.get());
        f.seekp(static_cast<std::streamoff>(p));
        f.put(static_cast<char>(original ^ mask));
        f.flush();
        const std::string reason = load();
        EXPECT_TRUE(Names(reason, file.string())) << "byte " << p;
        EXPECT_TRUE(Names(reason, "checksum mismatch")) << "byte " << p;
        f.seekp(static_cast<std::streamoff>(p));
        f.put(original);
      }
    }
  };
  flip_and_check(submap_file, fs::file_size(submap_file),
                 [&] { return store.LoadSubmaps().reason(); });
  flip_and_check(graph_file, fs::file_size(graph_file),
                 [&] { return store.LoadPoseGraph().reason(); });
  // Restored: loads again.
  EXPECT_TRUE(store.LoadSubmaps().ok());
  EXPECT_TRUE(store.LoadPoseGraph().ok());
}

TEST_F(PersistenceTest, TruncationAndTrailingBytesAreReported) {
  {
    SubmapStore store = OpenStore();
    ASSERT_TRUE(store.WriteSubmap(SmallMazeSubmap()).ok());
    ASSERT_TRUE(store.WritePoseGraph(HandMadeGraph(1)).ok());
  }
  const SubmapStore store = OpenStore();
  const fs::path submap_file = dir_ / SubmapStore::SubmapFileName(SmallMazeSubmap().id);
  const fs::path graph_file = dir_ / SubmapStore::kPoseGraphFileName;
  for (const fs::path& file : {submap_file, graph_file}) {
    const std::vector<uint8_t> full = ReadBytes(file);
    auto load = [&] {
      return file == submap_file ? store.LoadSubmaps().reason() : store.LoadPoseGraph().reason();
    };
    std::vector<size_t> lengths;
    for (size_t n = 0; n < 40; ++n) lengths.push_back(n);
    for (size_t n = 40; n < full.size(); n += full.size() / 100 + 1) lengths.push_back(n);
    lengths.push_back(full.size() - 1);
    for (size_t n : lengths) {
      WriteBytes(file, std::vector<uint8_t>(full.begin(), full.begin() + n));
      const std::string reason = load();
      EXPECT_TRUE(Names(reason, file.string())) << n << " bytes";
      EXPECT_TRUE(Names(reason, "truncated")) << n << " bytes";
      if (n >= kPersistenceHeaderBytes) {
        EXPECT_TRUE(Names(reason, "(expected " + std::to_string(full.size() - n) + " more bytes)"))
            << n << " bytes";
      }
    }
    std::vector<uint8_t> longer = full;
    longer.insert(longer.end(), 3, uint8_t{0});
    WriteBytes(file, longer);
    EXPECT_TRUE(Names(load(), "3 trailing bytes"));
    WriteBytes(file, full);
  }
  EXPECT_TRUE(store.LoadSubmaps().ok());
  EXPECT_TRUE(store.LoadPoseGraph().ok());
}

TEST_F(PersistenceTest, WrongMagicOrVersionIsReported) {
  const SubmapStore store = OpenStore();
  Result<std::vector<uint8_t>> encoded = EncodeSubmap(TinySubmap());
  ASSERT_TRUE(encoded.ok()) << encoded.reason();
  const fs::path file = dir_ / "submap_000007.bin";

  std::vector<uint8_t> bytes = *encoded;
  std::memcpy(bytes.data(), "GLPGRAPH", 8);  // a pose graph's magic, in a sound header
  Reseal(bytes);
  WriteBytes(file, bytes);
  EXPECT_TRUE(Names(store.LoadSubmaps().reason(),
                    file.string() + ": bad magic \"GLPGRAPH\" (expected \"GLSUBMAP\")"));

  bytes = *encoded;
  PutU32(bytes, 8, 2);
  Reseal(bytes);
  WriteBytes(file, bytes);
  EXPECT_TRUE(Names(store.LoadSubmaps().reason(),
                    file.string() + ": unsupported format version 2 (supported: 1)"));

  // Some other file under a submap's name.
  const std::string text = "this is not a submap, but long enough to hold a header\n";
  WriteBytes(file, std::vector<uint8_t>(text.begin(), text.end()));
  EXPECT_TRUE(Names(store.LoadSubmaps().reason(), "bad magic \"this is \""));

  // A submap where the pose graph belongs.
  WriteBytes(dir_ / SubmapStore::kPoseGraphFileName, *encoded);
  EXPECT_TRUE(
      Names(store.LoadPoseGraph().reason(), "bad magic \"GLSUBMAP\" (expected \"GLPGRAPH\")"));
}

// A version-1 pose graph (no optimized-node count, no waiting closures) still reads: as every
// node optimized and nothing waiting. Version 3 is refused.
TEST(PersistenceCodec, PoseGraphVersion1StillReads) {
  PoseGraphState state = HandMadeGraph(2);
  state.waiting_closures.clear();
  Result<std::vector<uint8_t>> encoded = EncodePoseGraph(state);
  ASSERT_TRUE(encoded.ok()) << encoded.reason();
  std::vector<uint8_t> v1(encoded->begin(), encoded->end() - 12);  // the two counts, the CRC
  v1.resize(v1.size() + 4);
  PutU32(v1, 8, 1);
  Reseal(v1);
  Result<PoseGraphState> back = DecodePoseGraph(v1, "v1");
  ASSERT_TRUE(back.ok()) << back.reason();
  state.nodes_optimized = static_cast<uint32_t>(state.nodes.size());
  ExpectSameGraph(*back, state);

  std::vector<uint8_t> v3 = *encoded;
  PutU32(v3, 8, 3);
  Reseal(v3);
  EXPECT_TRUE(Names(DecodePoseGraph(v3, "v3").reason(),
                    "v3: unsupported format version 3 (supported: 1 to 2)"));
}

TEST_F(PersistenceTest, ImpossibleValuesAreReported) {
  Result<std::vector<uint8_t>> encoded = EncodeSubmap(TinySubmap());
  ASSERT_TRUE(encoded.ok()) << encoded.reason();
  ASSERT_EQ(encoded->size(), kTinySubmapBytes);
  ASSERT_EQ(GetU32(*encoded, kIdOffset), 7u);
  ASSERT_EQ(GetU32(*encoded, kVoxelsPerSideOffset), 2u);
  ASSERT_EQ(GetU32(*encoded, kBlockCountOffset), 1u);
  ASSERT_TRUE(DecodeSubmap(*encoded, "tiny").ok());

  auto decode_edited = [&](auto edit) {
    std::vector<uint8_t> bytes = *encoded;
    edit(bytes);
    Reseal(bytes);
    return DecodeSubmap(bytes, "tiny.bin").reason();
  };
  EXPECT_TRUE(Names(decode_edited([](auto& b) { PutU32(b, kVoxelsPerSideOffset, 3); }),
                    "tiny.bin: impossible layer config: layer.voxels_per_side: 3: must be a "
                    "power of two"));
  EXPECT_TRUE(Names(decode_edited([](auto& b) { PutU32(b, kBlockIndexOffset, 0x7fffffff); }),
                    "block index (2147483647, 0, 2) is outside"));
  EXPECT_TRUE(Names(decode_edited([](auto& b) { PutU32(b, kScanCountOffset, 0xffffffffu); }),
                    "scan count 4294967295 exceeds the limit"));
  EXPECT_TRUE(Names(decode_edited([](auto& b) { PutU32(b, kScanCountOffset, 5); }),
                    "the body ends inside 5 records of scan count"));
  EXPECT_TRUE(Names(decode_edited([](auto& b) { PutU32(b, kBlockCountOffset, 2); }),
                    "the body ends inside"));
  EXPECT_TRUE(Names(decode_edited([](auto& b) { PutU32(b, kUsedOffset, 2); }),
                    "block (-1, 0, 2) has used = 2 but 3 observed voxels"));
  EXPECT_TRUE(Names(decode_edited([](auto& b) {  // the first scan's R(0, 0): 1.0 -> 2.0
                      PutU64(b, kFirstRotationOffset, std::bit_cast<uint64_t>(2.0));
                    }),
                    "T_O_S of scan 0 has no rotation matrix"));
  EXPECT_TRUE(Names(decode_edited([](auto& b) { b.insert(b.end() - 4, 5, uint8_t{0}); }),
                    "5 unread bytes at the end of the body"));

  // The name says 8, the file holds submap 7.
  {
    const SubmapStore store = OpenStore();
    WriteBytes(dir_ / "submap_000008.bin", *encoded);
    EXPECT_TRUE(Names(store.LoadSubmaps().reason(),
                      "submap_000008.bin: holds submap 7, not the submap 8 its name says"));
    fs::remove(dir_ / "submap_000008.bin");
    WriteBytes(dir_ / "submap_7.bin", *encoded);
    EXPECT_TRUE(
        Names(store.LoadSubmaps().reason(), "submap_7.bin: not a canonical submap file name"));
  }
}

TEST_F(PersistenceTest, InvalidValuesAreNotWritten) {
  SubmapStore store = OpenStore();
  voxel::Submap skewed = TinySubmap();
  skewed.T_O_S[1].matrix()(0, 1) = -1.1;
  EXPECT_TRUE(Names(store.WriteSubmap(skewed).reason(),
                    "submap 7: T_O_S of scan 1 has no rotation matrix"));
  voxel::Submap miscounted = TinySubmap();
  miscounted.tsdf.Find(voxel::BlockIndex(-1, 0, 2))->used = 4;
  EXPECT_TRUE(Names(store.WriteSubmap(miscounted).reason(), "has used = 4 but 3 observed"));
  voxel::Submap unpaired = TinySubmap();
  unpaired.T_O_S.pop_back();
  EXPECT_TRUE(Names(store.WriteSubmap(unpaired).reason(), "2 scan stamps but 1 scan poses"));
  voxel::Submap reversed = TinySubmap();
  std::swap(reversed.start, reversed.end);
  EXPECT_TRUE(Names(store.WriteSubmap(reversed).reason(), "is after end"));
  voxel::Submap lost = TinySubmap();
  lost.T_O_M = Pose4Dof(Vector3(std::nan(""), 0.0, 0.0), 0.0);
  EXPECT_TRUE(Names(store.WriteSubmap(lost).reason(), "T_O_M is not finite"));
  EXPECT_FALSE(fs::exists(dir_ / "submap_000007.bin"));

  PoseGraphState dangling = HandMadeGraph(1);
  dangling.loop_closures[0].id_b = 3;
  EXPECT_TRUE(Names(store.WritePoseGraph(dangling).reason(),
                    "loop closure 0 (5 -> 3) does not join two different nodes"));
  PoseGraphState unsorted = HandMadeGraph(1);
  std::swap(unsorted.nodes[0], unsorted.nodes[1]);
  EXPECT_TRUE(Names(store.WritePoseGraph(unsorted).reason(), "not strictly increasing"));
  PoseGraphState overcounted = HandMadeGraph(1);
  overcounted.nodes_optimized = 5;
  EXPECT_TRUE(Names(store.WritePoseGraph(overcounted).reason(), "5 optimized nodes of only 4"));
  PoseGraphState sheared = HandMadeGraph(1);
  sheared.waiting_closures[0].T_B_S.matrix()(0, 1) += 0.1;
  EXPECT_TRUE(Names(store.WritePoseGraph(sheared).reason(),
                    "waiting loop closure 0 T_B_S has no rotation matrix"));
  EXPECT_FALSE(fs::exists(dir_ / SubmapStore::kPoseGraphFileName));
}

TEST_F(PersistenceTest, LeftoverTemporariesAreIgnoredAndRemoved) {
  {
    SubmapStore store = OpenStore();
    ASSERT_TRUE(store.WriteSubmap(TinySubmap()).ok());
    ASSERT_TRUE(store.WritePoseGraph(HandMadeGraph(1)).ok());
  }
  // What a writer killed mid-write leaves: part of a submap and of a pose graph.
  const std::vector<uint8_t> partial = ReadBytes(dir_ / "submap_000007.bin");
  WriteBytes(dir_ / "submap_000008.bin.tmp",
             std::vector<uint8_t>(partial.begin(), partial.begin() + 100));
  WriteBytes(dir_ / "pose_graph.bin.tmp", {1, 2, 3});
  WriteBytes(dir_ / "notes.txt", {'h', 'i'});  // not ours: neither read nor removed

  SubmapStore store = OpenStore();
  EXPECT_EQ(store.removed_temporaries(),
            (std::vector<std::string>{"pose_graph.bin.tmp", "submap_000008.bin.tmp"}));
  EXPECT_FALSE(fs::exists(dir_ / "submap_000008.bin.tmp"));
  EXPECT_TRUE(fs::exists(dir_ / "notes.txt"));
  Result<std::vector<voxel::Submap>> loaded = store.LoadSubmaps();
  ASSERT_TRUE(loaded.ok()) << loaded.reason();
  ASSERT_EQ(loaded->size(), 1u);
  EXPECT_EQ((*loaded)[0].id, 7u);
  ASSERT_TRUE(store.LoadPoseGraph().ok());

  // One appearing while the store is open is ignored by the loaders too.
  WriteBytes(dir_ / "submap_000009.bin.tmp", {0});
  loaded = store.LoadSubmaps();
  ASSERT_TRUE(loaded.ok()) << loaded.reason();
  EXPECT_EQ(loaded->size(), 1u);
}

TEST_F(PersistenceTest, SameIdTwiceIsOkOnlyForTheSameSubmap) {
  SubmapStore store = OpenStore();
  ASSERT_TRUE(store.WriteSubmap(TinySubmap()).ok());
  const fs::path file = dir_ / "submap_000007.bin";
  const std::vector<uint8_t> stored = ReadBytes(file);
  // A repeated delivery of the same submap.
  EXPECT_TRUE(store.WriteSubmap(TinySubmap()).ok());
  voxel::Submap changed = TinySubmap();
  changed.tsdf.Find(voxel::BlockIndex(-1, 0, 2))->at(5).weighted_distance += 1;
  const Status status = store.WriteSubmap(changed);
  EXPECT_TRUE(
      Names(status.reason(), "submap 7: " + file.string() + " already holds a different submap"));
  EXPECT_EQ(ReadBytes(file), stored);
  Result<std::vector<voxel::Submap>> loaded = store.LoadSubmaps();
  ASSERT_TRUE(loaded.ok()) << loaded.reason();
  ASSERT_EQ(loaded->size(), 1u);
  ExpectSameSubmap(TinySubmap(), (*loaded)[0]);
}

TEST_F(PersistenceTest, OpenCreatesMissingDirectories) {
  const fs::path nested = dir_ / "run_3" / "submaps";
  Result<SubmapStore> store = SubmapStore::Open(nested);
  ASSERT_TRUE(store.ok()) << store.reason();
  EXPECT_TRUE(fs::is_directory(nested));
  ASSERT_TRUE(store->WriteSubmap(TinySubmap()).ok());
  EXPECT_TRUE(fs::exists(nested / "submap_000007.bin"));
  EXPECT_TRUE(Names(SubmapStore::Open("").reason(), "empty path"));
}

TEST_F(PersistenceTest, SecondStoreOnTheSameDirectoryIsRefused) {
  {
    SubmapStore first = OpenStore();
    Result<SubmapStore> second = SubmapStore::Open(dir_);
    EXPECT_TRUE(Names(second.reason(), "is in use"));
    SubmapStore moved = std::move(first);  // the lock moves with the store
    EXPECT_FALSE(SubmapStore::Open(dir_).ok());
  }
  EXPECT_TRUE(SubmapStore::Open(dir_).ok());
  const fs::path not_a_dir = dir_ / "file";
  WriteBytes(not_a_dir, {0});
  EXPECT_TRUE(Names(SubmapStore::Open(not_a_dir).reason(), not_a_dir.string()));
}

// The encoding of TinySubmap, fixed: a change to these bytes is a format change (bump the
// version and keep reading version 1).
constexpr const char* kTinySubmapHex =
    "474c5355424d415001000000750100000000000069a3cc2507000000002f68590000000000f15365"
    "00000000000000000000f43f00000000000004c0000000000000e83f000000000000e03f02000000"
    "002f685900000000000000000000e03f000000000000d03f000000000000f03f000000000000f03f"
    "000000000000000000000000000000000000000000000000000000000000f03f0000000000000000"
    "00000000000000000000000000000000000000000000f03f00f1536500000000000000000000f03f"
    "000000000000004000000000000008400000000000000000000000000000f0bf0000000000000000"
    "000000000000f03f0000000000000000000000000000000000000000000000000000000000000000"
    "000000000000f03f000000000000d03f0200000001000000ffffffff000000000200000003000000"
    "a10020d1ffffffffff000c0000030000003930000000000000000400000100000000000000000000"
    "000002000001000000cdb7f9f1";

std::string Hex(const std::vector<uint8_t>& bytes) {
  static const char* kDigits = "0123456789abcdef";
  std::string out;
  for (uint8_t b : bytes) {
    out.push_back(kDigits[b >> 4]);
    out.push_back(kDigits[b & 15]);
  }
  return out;
}

TEST(PersistenceCodec, GoldenBytesOfATinySubmap) {
  Result<std::vector<uint8_t>> encoded = EncodeSubmap(TinySubmap());
  ASSERT_TRUE(encoded.ok()) << encoded.reason();
  const std::vector<uint8_t>& b = *encoded;
  // Fields read by hand from the layout in persistence.h.
  ASSERT_EQ(b.size(), kTinySubmapBytes);
  EXPECT_EQ(std::string(b.begin(), b.begin() + 8), "GLSUBMAP");
  EXPECT_EQ(GetU32(b, 8), 1u);
  EXPECT_EQ(GetU32(b, 12), b.size());
  EXPECT_EQ(GetU32(b, 20), Crc32(std::span<const uint8_t>(b.data(), 20)));
  EXPECT_EQ(GetU32(b, kIdOffset), 7u);
  EXPECT_EQ(GetU32(b, 28), 1'500'000'000u);  // start, low half
  EXPECT_EQ(GetU32(b, kScanCountOffset), 2u);
  EXPECT_EQ(GetU32(b, kBlockIndexOffset), 0xffffffffu);  // block x = -1
  EXPECT_EQ(GetU32(b, kUsedOffset), 3u);
  EXPECT_EQ(b[kUsedOffset + 4], 0b10100001);  // voxels 0, 5 and 7 present
  EXPECT_EQ(GetU32(b, b.size() - 4), Crc32(std::span<const uint8_t>(b.data(), b.size() - 4)));
  EXPECT_EQ(Hex(b), kTinySubmapHex);
  Result<voxel::Submap> decoded = DecodeSubmap(b, "golden");
  ASSERT_TRUE(decoded.ok()) << decoded.reason();
  ExpectSameSubmap(TinySubmap(), *decoded);
}

// A writer SIGKILLed at arbitrary instants: every submap whose WriteSubmap returned is loaded,
// bit exact, and nothing else is (no partial file survives as a submap).
TEST_F(PersistenceTest, KilledWriterLosesNoAcknowledgedSubmap) {
  const std::vector<ProcessedSubmap>& maze = ShortFlight();  // computed before forking
  ASSERT_GE(maze.size(), 4u);
  Rng rng(5, "submaps/test/kill");
  for (int run = 0; run < 10; ++run) {
    fs::remove_all(dir_);
    int acks[2];
    ASSERT_EQ(::pipe(acks), 0);
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      ::close(acks[0]);
      Result<SubmapStore> store = SubmapStore::Open(dir_);
      if (!store.ok()) ::_exit(2);
      for (uint32_t i = 0; i < maze.size(); ++i) {
        PoseGraphState graph;
        graph.version = i + 1;
        for (uint32_t k = 0; k <= i; ++k) graph.nodes.push_back({k, maze[k].submap.T_O_M, {}});
        if (!store->WriteSubmap(maze[i].submap).ok() || !store->WritePoseGraph(graph).ok()) {
          ::_exit(3);
        }
        const char ack = static_cast<char>(i);
        if (::write(acks[1], &ack, 1) != 1) ::_exit(4);
      }
      ::_exit(0);
    }
    ::close(acks[1]);
    // Kill after run % 4 acknowledged submaps, up to 15 ms into what the writer does next.
    int acknowledged = 0;
    char ack;
    while (acknowledged < run % 4 && ::read(acks[0], &ack, 1) == 1) ++acknowledged;
    std::this_thread::sleep_for(std::chrono::microseconds(rng.UniformIndex(15000)));
    ::kill(child, SIGKILL);
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ::close(acks[0]);
    ASSERT_TRUE(WIFSIGNALED(status) || (WIFEXITED(status) && WEXITSTATUS(status) == 0))
        << "run " << run << ": the writer failed with " << status;

    SubmapStore store = OpenStore();
    for (const std::string& name : store.removed_temporaries()) {  // killed mid-write
      EXPECT_TRUE(name == "pose_graph.bin.tmp" ||
                  (name.starts_with("submap_") && name.ends_with(".bin.tmp")))
          << name;
    }
    Result<std::vector<voxel::Submap>> loaded = store.LoadSubmaps();
    ASSERT_TRUE(loaded.ok()) << "run " << run << ": " << loaded.reason();
    ASSERT_GE(loaded->size(), static_cast<size_t>(acknowledged)) << "run " << run;
    for (size_t i = 0; i < loaded->size(); ++i) ExpectSameSubmap(maze[i].submap, (*loaded)[i]);
    Result<std::optional<PoseGraphState>> graph = store.LoadPoseGraph();
    ASSERT_TRUE(graph.ok()) << "run " << run << ": " << graph.reason();
    if (acknowledged > 0) {
      ASSERT_TRUE(graph->has_value());
      EXPECT_GE((*graph)->version, static_cast<uint64_t>(acknowledged));
      EXPECT_LE((*graph)->nodes.size(), loaded->size());  // written after its submap
    }
  }
}

}  // namespace
}  // namespace glocal::submaps

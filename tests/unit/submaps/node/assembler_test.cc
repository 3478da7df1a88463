// Submaps assembled from the sliding window's two streams (header + block batches), as the
// submaps node receives them: complete ones come out once, in id order, with their voxels;
// gaps, duplicates and bad input are dropped and counted.

#include "glocal/voxel/wire/submap_assembler.h"

#include <memory>

#include <gtest/gtest.h>

#include "glocal/transport/convert.h"
#include "test_support.h"  // tests/unit/submaps

namespace glocal::submaps {
namespace {

namespace mapping = glocal_msgs::mapping;
using voxel::wire::TsdfBatch;

std::unique_ptr<mapping::Submap> Header(const voxel::Submap& s) {
  auto m = std::make_unique<mapping::Submap>();
  m->submap_id(s.id);
  m->T_O_M(transport::ToWire(s.T_O_M));
  m->start(transport::ToWire(s.start));
  m->end(transport::ToWire(s.end));
  m->num_blocks(static_cast<uint32_t>(s.tsdf.num_blocks()));
  m->num_scans(static_cast<uint32_t>(s.T_O_S.size()));
  for (size_t i = 0; i < s.T_O_S.size(); ++i) {
    m->scan_stamps()[i] = transport::ToWire(s.scan_stamps[i]);
    m->T_O_S()[i] = transport::ToWire(s.T_O_S[i]);
  }
  return m;
}

// The submap's blocks as one update of `per_batch` blocks per batch.
std::vector<std::unique_ptr<TsdfBatch>> Batches(const voxel::Submap& s, uint64_t seq,
                                                size_t per_batch = 32) {
  const std::vector<voxel::BlockIndex> blocks = s.tsdf.SortedBlocks();
  const size_t count = (blocks.size() + per_batch - 1) / per_batch;
  std::vector<std::unique_ptr<TsdfBatch>> out;
  for (size_t i = 0; i < count; ++i) {
    auto b = std::make_unique<TsdfBatch>();
    const size_t end = std::min(blocks.size(), (i + 1) * per_batch);
    voxel::wire::FillBatch(s.tsdf, {blocks.begin() + i * per_batch, blocks.begin() + end}, *b);
    b->map_id(s.id);
    b->batch_index(static_cast<uint32_t>(i));
    b->batch_count(static_cast<uint32_t>(count));
    b->update_seq(seq);
    b->snapshot(true);
    out.push_back(std::move(b));
  }
  return out;
}

// What a wire round trip of the submap's TSDF gives.
voxel::TsdfLayer OverTheWire(const voxel::TsdfLayer& layer) {
  voxel::wire::TsdfWireLayer wire(layer.config());
  const voxel::Submap holder{
      .id = 0, .start = {}, .end = {}, .T_O_M = {}, .scan_stamps = {}, .T_O_S = {}, .tsdf = layer};
  for (const auto& b : Batches(holder, 0, 128)) {
    voxel::wire::ApplyBatch(*b, wire);
  }
  return voxel::wire::ToTsdfLayer(wire);
}

void ExpectSame(const voxel::TsdfLayer& a, const voxel::TsdfLayer& b) {
  ASSERT_EQ(a.SortedBlocks(), b.SortedBlocks());
  for (const voxel::BlockIndex& i : a.SortedBlocks()) {
    EXPECT_EQ(a.Find(i)->voxels(), b.Find(i)->voxels());
  }
}

TEST(SubmapAssembler, HeaderAndBlocksInAnyOrderGiveTheSubmapOnce) {
  const auto& maze = test::MazeSubmaps();
  const voxel::Submap& s0 = maze[0].submap;
  const voxel::Submap& s1 = maze[1].submap;
  voxel::wire::SubmapAssembler a(s0.tsdf.config());
  // Submap 1's blocks before its header; submap 0's header before its blocks.
  ASSERT_TRUE(a.AddHeader(*Header(s0)).ok());
  for (const auto& b : Batches(s1, 7)) ASSERT_TRUE(a.AddBatch(*b).ok());
  EXPECT_TRUE(a.TakeComplete().empty());
  for (const auto& b : Batches(s0, 3)) ASSERT_TRUE(a.AddBatch(*b).ok());
  ASSERT_TRUE(a.AddHeader(*Header(s1)).ok());
  std::vector<voxel::Submap> done = a.TakeComplete();
  ASSERT_EQ(done.size(), 2u);
  EXPECT_EQ(done[0].id, s0.id);
  EXPECT_EQ(done[1].id, s1.id);
  for (size_t k = 0; k < 2; ++k) {
    const voxel::Submap& want = k == 0 ? s0 : s1;
    EXPECT_TRUE(done[k].T_O_M.IsApprox(want.T_O_M, 0.0));
    EXPECT_EQ(done[k].start, want.start);
    EXPECT_EQ(done[k].end, want.end);
    EXPECT_EQ(done[k].scan_stamps, want.scan_stamps);
    ASSERT_EQ(done[k].T_O_S.size(), want.T_O_S.size());
    ExpectSame(done[k].tsdf, OverTheWire(want.tsdf));
  }
  EXPECT_EQ(a.pending(), 0u);
  // Repeated deliveries of a completed submap are duplicates, not new submaps.
  ASSERT_TRUE(a.AddHeader(*Header(s0)).ok());
  for (const auto& b : Batches(s0, 3)) ASSERT_TRUE(a.AddBatch(*b).ok());
  EXPECT_TRUE(a.TakeComplete().empty());
  EXPECT_EQ(a.stats().duplicates, 1u + Batches(s0, 3).size());
  EXPECT_EQ(a.stats().completed, 2u);
}

TEST(SubmapAssembler, WireRoundTripKeepsDistancesAndWeights) {
  const voxel::TsdfLayer& layer = test::MazeSubmaps()[2].submap.tsdf;
  const voxel::TsdfLayer back = OverTheWire(layer);
  ASSERT_EQ(back.num_blocks(), layer.num_blocks());
  size_t observed = 0;
  layer.ForEachBlock([&](const voxel::TsdfBlock& b) {
    const voxel::TsdfBlock& c = *back.Find(b.index());
    EXPECT_EQ(c.used, b.used);
    for (int32_t v = 0; v < layer.grid().voxels_per_block(); ++v) {
      ASSERT_EQ(c.at(v).observed(), b.at(v).observed());
      if (!b.at(v).observed()) continue;
      ++observed;
      EXPECT_EQ(c.at(v).weight, b.at(v).weight);
      EXPECT_NEAR(c.at(v).distance_m(), b.at(v).distance_m(), 1e-6);
    }
  });
  EXPECT_GT(observed, 10000u);
}

TEST(SubmapAssembler, AGapDropsTheUpdateUntilARepeatCompletesIt) {
  const voxel::Submap& s = test::MazeSubmaps()[0].submap;
  voxel::wire::SubmapAssembler a(s.tsdf.config());
  ASSERT_TRUE(a.AddHeader(*Header(s)).ok());
  auto batches = Batches(s, 1, 4);
  ASSERT_GE(batches.size(), 3u);
  ASSERT_TRUE(a.AddBatch(*batches[0]).ok());
  ASSERT_TRUE(a.AddBatch(*batches.back()).ok());  // batches in between lost
  EXPECT_TRUE(a.TakeComplete().empty());
  EXPECT_EQ(a.stats().restarts, 1u);
  for (const auto& b : Batches(s, 2, 4)) ASSERT_TRUE(a.AddBatch(*b).ok());
  EXPECT_EQ(a.TakeComplete().size(), 1u);
}

TEST(SubmapAssembler, BadInputIsRejectedWithAReason) {
  const voxel::Submap& s = test::MazeSubmaps()[0].submap;
  voxel::wire::SubmapAssembler a(s.tsdf.config());
  auto h = Header(s);
  h->num_scans(0);
  Status st = a.AddHeader(*h);
  EXPECT_NE(st.reason().find("num_scans"), std::string::npos) << st.reason();
  h = Header(s);
  h->scan_stamps()[1] = h->scan_stamps()[0];
  st = a.AddHeader(*h);
  EXPECT_NE(st.reason().find("not increasing"), std::string::npos) << st.reason();
  auto b = Batches(s, 1);
  b[0]->voxel_size_m(0.1f);
  st = a.AddBatch(*b[0]);
  EXPECT_NE(st.reason().find("voxel_size_m"), std::string::npos) << st.reason();
  EXPECT_EQ(a.stats().invalid, 3u);
  EXPECT_TRUE(a.TakeComplete().empty());
}

TEST(SubmapAssembler, SubmapsAlreadyPersistedAreDuplicates) {
  const voxel::Submap& s = test::MazeSubmaps()[1].submap;
  voxel::wire::SubmapAssembler a(s.tsdf.config());
  a.SetCompletedThrough(s.id);
  ASSERT_TRUE(a.AddHeader(*Header(s)).ok());
  for (const auto& b : Batches(s, 1)) ASSERT_TRUE(a.AddBatch(*b).ok());
  EXPECT_TRUE(a.TakeComplete().empty());
  EXPECT_EQ(a.pending(), 0u);
}

}  // namespace
}  // namespace glocal::submaps

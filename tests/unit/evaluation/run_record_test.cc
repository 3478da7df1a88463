#include "glocal/evaluation/run_record.h"

#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_support.h"

namespace glocal::evaluation {
namespace {

std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(TimeSeriesWriter, WritesTheHeaderAndExactRowsThatReadBack) {
  const auto dir = test::ScratchDir("timeseries");
  auto writer = TimeSeriesWriter::Open(dir / "timeseries.csv");
  ASSERT_TRUE(writer.ok()) << writer.reason();
  const TimeSeriesRow a{1.0, 12.5, 25.0, 600.25, 3.5, 0.125, 1.5, 0, 10};
  const TimeSeriesRow b{2.0, 0.1, 1.0 / 3.0, 1e-300, 123456.789, 0.0, -2.75, 3, 20};
  ASSERT_TRUE(writer->Append(a).ok());
  ASSERT_TRUE(writer->Append(b).ok());
  const std::string text = ReadText(dir / "timeseries.csv");
  EXPECT_EQ(text.substr(0, text.find('\n')), kTimeSeriesHeader);
  EXPECT_EQ(text, std::string(kTimeSeriesHeader) + "\n1,12.5,25,600.25,3.5,0.125,1.5,0,10\n" +
                      "2,0.1,0.3333333333333333,1e-300,123456.789,0,-2.75,3,20\n");
  const auto rows = ReadTimeSeries(dir / "timeseries.csv");
  ASSERT_TRUE(rows.ok()) << rows.reason();
  ASSERT_EQ(rows->size(), 2u);
  EXPECT_EQ((*rows)[0], a);
  EXPECT_EQ((*rows)[1], b);  // bit-exact round trip
  std::filesystem::remove_all(dir);
}

TEST(TimeSeriesWriter, OpenFailsWithThePath) {
  const auto writer = TimeSeriesWriter::Open("/nonexistent_glocal_dir/timeseries.csv");
  ASSERT_FALSE(writer.ok());
  EXPECT_NE(writer.reason().find("/nonexistent_glocal_dir/timeseries.csv"), std::string::npos);
}

TEST(ReadTimeSeries, RejectsMalformedFiles) {
  const auto dir = test::ScratchDir("bad_timeseries");
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return dir / name;
  };
  const std::string header = std::string(kTimeSeriesHeader) + "\n";
  const auto no_header = ReadTimeSeries(write("a.csv", "t_s,coverage\n1,2\n"));
  ASSERT_FALSE(no_header.ok());
  EXPECT_NE(no_header.reason().find("header"), std::string::npos);
  const auto short_row = ReadTimeSeries(write("b.csv", header + "1,2,3\n"));
  ASSERT_FALSE(short_row.ok());
  EXPECT_NE(short_row.reason().find("line 2: 3 fields"), std::string::npos) << short_row.reason();
  const auto bad_number = ReadTimeSeries(write("c.csv", header + "1,2,3,4,5,6,x7,0,0\n"));
  ASSERT_FALSE(bad_number.ok());
  EXPECT_NE(bad_number.reason().find("field 7 'x7'"), std::string::npos) << bad_number.reason();
  const auto negative_count = ReadTimeSeries(write("d.csv", header + "1,2,3,4,5,6,7,0,-1\n"));
  ASSERT_FALSE(negative_count.ok());
  EXPECT_FALSE(ReadTimeSeries(dir / "missing.csv").ok());
  std::filesystem::remove_all(dir);
}

TEST(TrajectoryWriter, WritesEverySampleWithExactTimes) {
  const auto dir = test::ScratchDir("trajectory");
  TrajectoryMetrics metrics;
  metrics.Add(SimTime::FromNanoseconds(0), Pose4Dof({0, 0, 1}, 0.0), Pose4Dof({0, 0, 1}, 0.0));
  metrics.Add(SimTime::FromNanoseconds(100), Pose4Dof({0.5, -1, 1}, 0.25),
              Pose4Dof({0.5, -1, 1.125}, 0.5));
  metrics.Add(SimTime::FromNanoseconds(12'300'000'000), Pose4Dof({2, 3, 4}, -1.5),
              Pose4Dof({2.25, 3, 4}, -1.25));
  const std::string expected = std::string(kTrajectoryHeader) + "\n" + "0,0,0,1,0,0,0,1,0\n" +
                               "0.0000001,0.5,-1,1,0.25,0.5,-1,1.125,0.5\n" +
                               "12.3,2,3,4,-1.5,2.25,3,4,-1.25\n";
  // Pose4Dof keeps yaw wrapped, which may round it; these values survive exactly.
  ASSERT_EQ(metrics.samples()[1].true_W.yaw(), 0.25);
  {
    auto writer = TrajectoryWriter::Open(dir / "streamed.csv");
    ASSERT_TRUE(writer.ok()) << writer.reason();
    for (const auto& sample : metrics.samples()) ASSERT_TRUE(writer->Append(sample).ok());
  }
  EXPECT_EQ(ReadText(dir / "streamed.csv"), expected);
  ASSERT_TRUE(WriteTrajectoryCsv(dir / "trajectory.csv", metrics.samples()).ok());
  EXPECT_EQ(ReadText(dir / "trajectory.csv"), expected);
  // And it reads back: poses exactly, times to the nanosecond, distances summed again.
  const auto read = ReadTrajectory(dir / "trajectory.csv");
  ASSERT_TRUE(read.ok()) << read.reason();
  ASSERT_EQ(read->size(), metrics.size());
  for (size_t i = 0; i < read->size(); ++i) {
    const TrajectorySample& a = (*read)[i];
    const TrajectorySample& b = metrics.samples()[i];
    EXPECT_EQ(a.t, b.t) << i;
    EXPECT_TRUE(a.true_W.IsApprox(b.true_W, 0.0)) << i;
    EXPECT_TRUE(a.estimate_O.IsApprox(b.estimate_O, 0.0)) << i;
    EXPECT_DOUBLE_EQ(a.distance_m, b.distance_m) << i;
  }
  std::filesystem::remove_all(dir);
}

TEST(ReadTrajectory, RejectsMalformedFiles) {
  const auto dir = test::ScratchDir("trajectory_bad");
  const auto write = [&](const char* name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return dir / name;
  };
  const auto missing = ReadTrajectory(dir / "none.csv");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.reason().find("none.csv"), std::string::npos);
  EXPECT_FALSE(ReadTrajectory(write("a.csv", "t_s,x\n0,1\n")).ok());
  const std::string header = std::string(kTrajectoryHeader) + "\n";
  const auto short_row = ReadTrajectory(write("b.csv", header + "0,0,0,0,0,0,0,0\n"));
  ASSERT_FALSE(short_row.ok());
  EXPECT_NE(short_row.reason().find("line 2: 8 fields"), std::string::npos) << short_row.reason();
  const auto word = ReadTrajectory(write("c.csv", header + "0,0,0,0,0,0,x,0,0\n"));
  ASSERT_FALSE(word.ok());
  EXPECT_NE(word.reason().find("field 7 'x'"), std::string::npos) << word.reason();
  std::filesystem::remove_all(dir);
}

TEST(Topdown, TwoRoomsSliceAndFiles) {
  // Two closed rooms (see reachable_test.cc), start in the left one at z = 1.0: the layers
  // with centres in [0.5, 1.5] are z indices 6..9 ([-1 + 0.25 k + 0.125]).
  const Eigen::AlignedBox3d box(Vector3(-1, -1, -1), Vector3(9, 5, 3));
  const auto space = ReachableSpace::Build(test::TwoRooms({0.125, 0.125, 0.125}, 4.0, 2.0, false),
                                           box, 0.25, {2.0, 2.0, 1.0});
  ASSERT_TRUE(space.ok()) << space.reason();
  const TopdownImage image = MakeTopdown(*space, 1.0);
  EXPECT_EQ(image.width, 40);
  EXPECT_EQ(image.height, 24);
  EXPECT_EQ(image.layer_first, 6);
  EXPECT_EQ(image.layer_last, 9);
  EXPECT_DOUBLE_EQ(image.z_min_m, 0.5);
  EXPECT_DOUBLE_EQ(image.z_max_m, 1.5);
  EXPECT_EQ(image.At(4, 10), kTopdownWall);          // x = 0.125: outer wall
  EXPECT_EQ(image.At(20, 10), kTopdownWall);         // the middle wall
  EXPECT_EQ(image.At(10, 10), kTopdownFree);         // inside the left room
  EXPECT_EQ(image.At(28, 10), kTopdownOther);        // the right room: free but unreachable
  EXPECT_EQ(image.At(1, 1), kTopdownOther);          // outside
  EXPECT_EQ(image.At(0, 0), image.pixels[23 * 40]);  // row 0 of the image is the largest y
  int free = 0;
  for (uint8_t p : image.pixels) free += p == kTopdownFree;
  EXPECT_EQ(free, 15 * 15);

  const auto dir = test::ScratchDir("topdown");
  ASSERT_TRUE(WriteTopdown(image, dir / "world_topdown.pgm", dir / "world_topdown.json").ok());
  const std::string pgm = ReadText(dir / "world_topdown.pgm");
  const std::string header = "P5\n40 24\n255\n";
  ASSERT_EQ(pgm.size(), header.size() + 40u * 24u);
  EXPECT_EQ(pgm.substr(0, header.size()), header);
  EXPECT_EQ(static_cast<uint8_t>(pgm[header.size() + (23 - 10) * 40 + 10]), kTopdownFree);
  const auto json = nlohmann::json::parse(ReadText(dir / "world_topdown.json"));
  EXPECT_EQ(json["origin_xy"], nlohmann::json::array({-1.0, -1.0}));
  EXPECT_EQ(json["resolution_m"], 0.25);
  EXPECT_EQ(json["width"], 40);
  EXPECT_EQ(json["height"], 24);
  EXPECT_EQ(json["z_range_m"], nlohmann::json::array({0.5, 1.5}));
  EXPECT_EQ(json["pixel_values"]["wall"], 0);
  std::filesystem::remove_all(dir);
}

TEST(TimeToReach, InterpolatesTheFirstCrossing) {
  std::vector<TimeSeriesRow> rows(5);
  const double reachable[] = {0, 40, 80, 100, 90};
  const double paper[] = {0, 20, 30, 35, 36};
  for (int i = 0; i < 5; ++i) {
    rows[i].t_s = i;
    rows[i].coverage_reachable_percent = reachable[i];
    rows[i].coverage_percent = paper[i];
  }
  EXPECT_DOUBLE_EQ(*TimeToReach(rows, 50.0, true), 1.25);
  EXPECT_DOUBLE_EQ(*TimeToReach(rows, 80.0, true), 2.0);
  EXPECT_DOUBLE_EQ(*TimeToReach(rows, 100.0, true), 3.0);
  EXPECT_DOUBLE_EQ(*TimeToReach(rows, 0.0, true), 0.0);
  EXPECT_FALSE(TimeToReach(rows, 100.5, true).has_value());
  EXPECT_DOUBLE_EQ(*TimeToReach(rows, 25.0, false), 1.5);
  EXPECT_FALSE(TimeToReach(rows, 40.0, false).has_value());
  EXPECT_FALSE(TimeToReach({}, 1.0, true).has_value());
}

}  // namespace
}  // namespace glocal::evaluation

// Runs the plot scripts on synthetic run folders written with the run-record writers.

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "glocal/evaluation/run_record.h"
#include "test_support.h"

namespace glocal::evaluation {
namespace {

const std::filesystem::path kScripts = GLOCAL_EVALUATION_SCRIPTS_DIR;

// Debian's python has matplotlib; a pyenv python3 first on PATH may not.
std::string Python() {
  return std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
}

struct RunResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

RunResult RunScript(const std::string& script, const std::filesystem::path& arg,
                    const std::filesystem::path& log) {
  const std::string command = Python() + " '" + (kScripts / script).string() + "' '" +
                              arg.string() + "' > '" + log.string() + "' 2>&1";
  const int status = std::system(command.c_str());
  RunResult result;
  if (status != -1 && WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
  std::ifstream in(log);
  std::ostringstream text;
  text << in.rdbuf();
  result.output = text.str();
  return result;
}

// A non-empty PNG file: the 8-byte signature and more.
bool IsPng(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  return in.gcount() == 8 && std::string(magic, 8) == "\x89PNG\r\n\x1a\n" &&
         std::filesystem::file_size(path) > 1000;
}

// A run folder: `seconds` rows of time series, a circle flown in the left room of the
// two-room world with a slowly drifting estimate, and its top-down image.
void WriteRun(const std::filesystem::path& dir, int seconds, double rate) {
  std::filesystem::create_directories(dir);
  auto series = TimeSeriesWriter::Open(dir / "timeseries.csv");
  ASSERT_TRUE(series.ok()) << series.reason();
  for (int t = 0; t <= seconds; ++t) {
    TimeSeriesRow row;
    row.t_s = t;
    row.coverage_reachable_percent = 100.0 * (1.0 - std::exp(-rate * t));
    row.coverage_percent = 0.4 * row.coverage_reachable_percent;
    row.observed_volume_m3 = row.coverage_percent * 0.8;
    row.distance_m = 0.8 * t;
    row.scans = static_cast<uint64_t>(10 * t);
    ASSERT_TRUE(series->Append(row).ok());
  }
  TrajectoryMetrics metrics;
  for (int i = 0; i <= 10 * seconds; ++i) {
    const double a = 0.02 * i;
    const Vector3 p(2.0 + 1.2 * std::cos(a), 2.0 + 1.2 * std::sin(a), 1.0);
    metrics.Add(SimTime::FromSeconds(0.1 * i), Pose4Dof(p, a),
                Pose4Dof(p + Vector3(0.002 * i, -0.001 * i, 0.0), a + 0.0001 * i));
  }
  ASSERT_TRUE(WriteTrajectoryCsv(dir / "trajectory.csv", metrics.samples()).ok());
  const auto space = ReachableSpace::Build(
      test::TwoRooms({0.125, 0.125, 0.125}, 4.0, 2.0, true, 1.125, 2.125, 1.625),
      Eigen::AlignedBox3d(Vector3(-1, -1, -1), Vector3(9, 5, 3)), 0.25, {2.0, 2.0, 1.0});
  ASSERT_TRUE(space.ok()) << space.reason();
  ASSERT_TRUE(
      WriteTopdown(MakeTopdown(*space, 1.0), dir / "world_topdown.pgm", dir / "world_topdown.json")
          .ok());
}

TEST(PlotRun, WritesBothFigures) {
  const auto dir = test::ScratchDir("plot_run");
  WriteRun(dir, 30, 0.1);
  const RunResult result = RunScript("plot_run.py", dir, dir / "log.txt");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_TRUE(IsPng(dir / "coverage.png"));
  EXPECT_TRUE(IsPng(dir / "map_topdown.png"));
  std::filesystem::remove_all(dir);
}

TEST(PlotRun, MissingInputNamesTheFile) {
  const auto dir = test::ScratchDir("plot_run_missing");
  WriteRun(dir, 5, 0.1);
  std::filesystem::remove(dir / "trajectory.csv");
  const RunResult result = RunScript("plot_run.py", dir, dir / "log.txt");
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_NE(result.output.find("trajectory.csv"), std::string::npos) << result.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "map_topdown.png"));
  std::filesystem::remove_all(dir);
}

TEST(PlotExperiment, MeanAndStdPerGroup) {
  const auto dir = test::ScratchDir("plot_experiment");
  std::ofstream runs(dir / "runs.csv");
  runs << "id,mission,drift,seed,run_dir,status,extra_column\n";
  int id = 0;
  for (const std::string drift : {"none", "moderate"}) {
    for (int seed = 1; seed <= 3; ++seed, ++id) {
      const std::string name = "run_" + std::to_string(id);
      // Runs of different lengths: the short ones hold their last value.
      WriteRun(dir / name, 20 + 10 * seed, 0.05 * seed);
      // Relative and absolute run folders are both accepted.
      const std::string run_dir = seed == 2 ? (dir / name).string() : name;
      runs << id << ",maze," << drift << "," << seed << "," << run_dir << ",done,x\n";
    }
  }
  runs.close();
  const RunResult result = RunScript("plot_experiment.py", dir, dir / "log.txt");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_TRUE(IsPng(dir / "coverage_mean_std.png"));
  std::filesystem::remove_all(dir);
}

TEST(PlotExperiment, MissingRunsCsvFails) {
  const auto dir = test::ScratchDir("plot_experiment_missing");
  const RunResult result = RunScript("plot_experiment.py", dir, dir / "log.txt");
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_NE(result.output.find("runs.csv"), std::string::npos) << result.output;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace glocal::evaluation

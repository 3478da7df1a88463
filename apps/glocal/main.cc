// glocal: starts a mission's process graph (or all of it in one process), supervises it and
// writes the run folder; runs experiments; writes the compose file of a mission.

#include <iostream>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "compose.h"
#include "experiment.h"
#include "glocal/app/component.h"
#include "glocal/transport/shutdown.h"
#include "replay.h"
#include "run.h"

namespace {

int Compose(const std::filesystem::path& mission_file) {
  using glocal::transport::ConfigDir;
  auto mission = glocal::app::LoadMission(mission_file, {});
  if (!mission.ok()) {
    glocal::app::PrintError(mission.reason());
    return glocal::app::kExitBadConfig;
  }
  // Inside the image the mission is found under the installed config folder.
  const auto config_dir = std::filesystem::weakly_canonical(ConfigDir());
  const auto file = std::filesystem::weakly_canonical(mission_file);
  const auto relative = file.lexically_relative(config_dir);
  if (relative.empty() || relative.begin()->string() == "..") {
    std::cerr << "compose: mission " << mission_file.string() << " is not under "
              << config_dir.string() << " (only config/ is installed into the image)\n";
    return glocal::app::kExitBadConfig;
  }
  std::cout << glocal::launcher::ComposeFile(*mission, relative.string());
  return glocal::app::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  std::stop_source& stop = glocal::transport::StopOnSignals();
  spdlog::set_pattern("[%H:%M:%S.%e] [glocal] [%l] %v");

  CLI::App cli{"glocal: autonomous exploration under odometry drift (GLocal, ROS-free)"};
  cli.require_subcommand(1);

  glocal::launcher::RunRequest run;
  std::string mission_file;
  std::string out;
  uint64_t seed = 0;
  std::string drift;
  std::vector<std::string> realtime;
  bool no_progress = false;
  auto* run_cmd = cli.add_subcommand(
      "run", "run a mission: one process per component (default) or one process");
  run_cmd->add_option("mission", mission_file, "mission YAML")
      ->required()
      ->check(CLI::ExistingFile);
  auto* seed_opt = run_cmd->add_option("--seed", seed, "seed of the run (overrides the mission's)");
  auto* drift_opt =
      run_cmd->add_option("--drift", drift, "drift level: none or config/drift/<LEVEL>.yaml");
  run_cmd->add_option("--out", out, "run folder (default runs/<mission>-<time>-seed<N>)");
  run_cmd->add_flag("--single-process", run.single_process,
                    "run every component as a thread of this process");
  auto* realtime_opt =
      run_cmd
          ->add_option("--realtime", realtime,
                       "wall-clock paced clock, FACTOR times real time (default 1)")
          ->expected(0, 1);
  run_cmd->add_option("--set", run.overrides.set, "override a config key: key.path=value")
      ->take_all();
  run_cmd->add_flag("--dry-run", run.dry_run, "print the commands that would start, start nothing");
  run_cmd->add_flag("--no-progress", no_progress, "no progress line");

  glocal::launcher::ExperimentRequest experiment;
  std::string experiment_file;
  auto* exp_cmd =
      cli.add_subcommand("experiment", "run missions x drift levels x seeds and aggregate");
  exp_cmd->add_option("experiment", experiment_file, "experiment YAML")
      ->required()
      ->check(CLI::ExistingFile);
  exp_cmd->add_option("--out", out, "experiment folder")->required();
  exp_cmd->add_option("--jobs", experiment.jobs, "runs at a time (each on its own DDS domain)");
  exp_cmd->add_flag("--resume", experiment.resume,
                    "keep the runs already finished in --out with the same config; run the rest");

  std::string compose_mission;
  auto* compose_cmd = cli.add_subcommand("compose", "print the docker compose file of a mission");
  compose_cmd->add_option("mission", compose_mission, "mission YAML under config/")
      ->required()
      ->check(CLI::ExistingFile);

  glocal::launcher::ReplayRequest replay;
  std::vector<double> replay_from;
  auto* replay_cmd = cli.add_subcommand(
      "replay-frontiers",
      "rebuild the frontier service from a run folder's submaps and pose graph; print as JSON "
      "its frontiers, which skeleton vertices reach each, and the closest-frontier answer");
  replay_cmd->add_option("run", replay.run_dir, "run folder")
      ->required()
      ->check(CLI::ExistingDirectory);
  replay_cmd
      ->add_option("--from", replay_from,
                   "start of the request, X Y Z in the odometry frame "
                   "(default: the run's last estimate)")
      ->expected(3);

  auto* list_cmd = cli.add_subcommand("components", "list the components this build can run");

  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return cli.exit(e) == 0 ? glocal::app::kExitOk : glocal::app::kExitBadConfig;
  }

  if (*run_cmd) {
    run.mission_file = mission_file;
    run.out = out;
    run.show_progress = !no_progress;
    if (*seed_opt) run.overrides.seed = seed;
    if (*drift_opt) run.overrides.drift = drift;
    if (*realtime_opt) {
      run.realtime_factor = 1.0;
      if (!realtime.empty()) {
        try {
          run.realtime_factor = std::stod(realtime.front());
        } catch (const std::exception&) {
          std::cerr << "--realtime=" << realtime.front() << ": expected a number\n";
          return glocal::app::kExitBadConfig;
        }
        if (*run.realtime_factor <= 0.0) {
          std::cerr << "--realtime=" << realtime.front() << ": must be > 0\n";
          return glocal::app::kExitBadConfig;
        }
      }
    }
    for (int i = 0; i < argc; ++i) run.command_line.push_back(argv[i]);
    return glocal::launcher::RunMission(run, stop.get_token()).exit_code;
  }
  if (*exp_cmd) {
    experiment.file = experiment_file;
    experiment.out = out;
    return glocal::launcher::RunExperiment(experiment, stop.get_token());
  }
  if (*compose_cmd) return Compose(compose_mission);
  if (*replay_cmd) {
    if (!replay_from.empty())
      replay.from_O = Eigen::Vector3d(replay_from[0], replay_from[1], replay_from[2]);
    auto report = glocal::launcher::ReplayFrontiers(replay);
    if (!report.ok()) {
      glocal::app::PrintError(report.reason());
      return glocal::app::kExitFailed;
    }
    std::cout << report->dump(2) << "\n";
    return glocal::app::kExitOk;
  }
  if (*list_cmd) {
    for (const auto& spec : glocal::app::Components()) std::cout << spec.name << "\n";
    return glocal::app::kExitOk;
  }
  return glocal::app::kExitBadConfig;
}

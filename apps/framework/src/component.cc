#include "glocal/app/component.h"

#include <sys/resource.h>

#include <chrono>
#include <fstream>
#include <iostream>
#include <thread>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "glocal/transport/lockstep.h"
#include "glocal/transport/shutdown.h"

namespace glocal::app {

namespace {

using SteadyClock = std::chrono::steady_clock;

std::chrono::nanoseconds Seconds(double s) {
  return std::chrono::nanoseconds(static_cast<int64_t>(s * 1e9));
}

transport::ClockOptions ClockOptionsOf(const MissionConfig& m) {
  transport::ClockOptions o;
  o.members = m.Components();
  o.lockstep = m.clock.mode == "lockstep";
  o.step_period = SimTime::FromSeconds(m.clock.step_period_s);
  o.realtime_factor = m.clock.realtime_factor;
  o.steps = m.Steps();
  o.start_timeout = Seconds(m.clock.start_timeout_s);
  o.step_timeout = Seconds(m.clock.step_timeout_s);
  return o;
}

double CpuSeconds(const rusage& u) {
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// CPU seconds and peak resident memory: of the process, or of the calling thread (CPU only;
// memory is per process).
nlohmann::json ResourceUsage(bool own_process) {
  rusage u{};
  getrusage(own_process ? RUSAGE_SELF : RUSAGE_THREAD, &u);
  rusage process{};
  getrusage(RUSAGE_SELF, &process);
  return {{"scope", own_process ? "process" : "thread"},
          {"cpu_s", CpuSeconds(u)},
          {"peak_rss_mb", static_cast<double>(process.ru_maxrss) / 1024.0}};
}

void WriteJson(const std::filesystem::path& file, const nlohmann::json& json) {
  std::filesystem::create_directories(file.parent_path());
  std::ofstream out(file);
  out << json.dump(2) << "\n";
}

}  // namespace

const ComponentSpec* FindComponent(const std::string& name) {
  for (const auto& spec : Components()) {
    if (spec.name == name) return &spec;
  }
  return nullptr;
}

Status RunComponent(const Mission& mission, const std::string& component, const RunOptions& options,
                    std::stop_token stop) {
  const ComponentSpec* spec = FindComponent(component);
  if (spec == nullptr) return Error{"unknown component '" + component + "'"};
  auto participant = transport::Participant::Create({.name = "glocal_" + component});
  if (!participant.ok()) return Error{participant.reason()};

  transport::NodeContext context{.component = component,
                                 .participant = **participant,
                                 .run_dir = options.run_dir,
                                 .seed = mission.config.seed,
                                 .lockstep = mission.config.clock.mode == "lockstep"};
  auto node = spec->make(mission.Section(component), context);
  if (!node.ok()) {
    participant->reset();
    return Error{component + ": " + node.reason()};
  }

  std::unique_ptr<transport::LockstepClock> clock;
  if (mission.config.ClockOwner() == component) {
    auto created = transport::LockstepClock::Create(**participant, ClockOptionsOf(mission.config));
    if (!created.ok()) {
      node->reset();
      participant->reset();
      return Error{created.reason()};
    }
    clock = std::move(created).value();
  }
  auto member = transport::LockstepMember::Create(**participant, component);
  if (!member.ok()) {
    clock.reset();
    node->reset();
    participant->reset();
    return Error{member.reason()};
  }

  // The clock runs beside the member loop and stops with it or with the process.
  std::stop_source clock_stop;
  std::stop_callback forward(stop, [&] { clock_stop.request_stop(); });
  Status clock_status;
  std::thread clock_thread;
  if (clock) {
    clock_thread = std::thread([&] { clock_status = clock->Run(clock_stop.get_token()); });
  }

  const auto ack_timeout = Seconds(mission.config.clock.ack_timeout_s);
  Status status;
  uint64_t steps = 0;
  double step_wall_total_s = 0.0;
  double step_wall_max_s = 0.0;
  double ack_wait_total_s = 0.0;  // in FinishStep: the readers' acknowledgments, then StepDone
  for (;;) {
    auto tick = (*member)->NextTick(stop);
    if (!tick.ok()) {
      status = Error{tick.reason()};
      break;
    }
    if (!tick->has_value()) break;
    const auto started = SteadyClock::now();
    if (Status s = (*node)->Step(**tick); !s.ok()) {
      status = Error{component + " step " + std::to_string((*tick)->step) + ": " + s.reason()};
      break;
    }
    const auto computed = SteadyClock::now();
    const double wall = std::chrono::duration<double>(computed - started).count();
    step_wall_total_s += wall;
    step_wall_max_s = std::max(step_wall_max_s, wall);
    if (Status s = (*member)->FinishStep(**tick, ack_timeout, (*node)->EndRunRequest()); !s.ok()) {
      status = s;
      break;
    }
    ack_wait_total_s += std::chrono::duration<double>(SteadyClock::now() - computed).count();
    ++steps;
  }
  if (!status.ok()) clock_stop.request_stop();
  if (clock_thread.joinable()) clock_thread.join();
  if (status.ok() && !clock_status.ok()) status = clock_status;
  if (Status s = (*node)->Finish(); !s.ok() && status.ok())
    status = Error{component + ": " + s.reason()};

  nlohmann::json summary = {
      {"component", component},
      {"ok", status.ok()},
      {"reason", status.reason()},
      {"steps", steps},
      {"ticks_skipped", (*member)->ticks_skipped()},
      {"step_wall_s_total", step_wall_total_s},
      {"step_wall_ms_max", step_wall_max_s * 1e3},
      {"ack_wait_s_total", ack_wait_total_s},
      {"node", (*node)->Summary()},
      {"resources", ResourceUsage(options.own_process)},
  };
  if (clock) {
    const auto stats = clock->stats();
    summary["clock"] = {{"steps", stats.steps},
                        {"start_wall_s", stats.start_wall_s},
                        {"run_wall_s", stats.run_wall_s},
                        {"late_steps", stats.late_steps},
                        {"end_reason", stats.end_reason},
                        {"ended_by", stats.ended_by},
                        {"members_left", stats.members_left},
                        {"step_wall_ms",
                         {{"p50", stats.step_ms_p50},
                          {"p90", stats.step_ms_p90},
                          {"p99", stats.step_ms_p99},
                          {"max", stats.step_ms_max}}}};
  }
  if (!options.run_dir.empty()) {
    WriteJson(options.run_dir / "components" / (component + ".json"), summary);
  }
  // The node before the member: its readers return their zero-copy loans while the writers'
  // processes still wait for this member to leave the clock (LockstepClock::Run). Endpoints
  // before the participant: deleting every entity is what leaves /dev/shm clean.
  node->reset();
  member->reset();
  clock.reset();
  participant->reset();
  return status;
}

void PrintError(std::string_view reason) {
  while (!reason.empty() && reason.back() == '\n') reason.remove_suffix(1);
  std::cerr << reason << std::endl;
}

int ComponentMain(const std::string& component, int argc, char** argv) {
  std::stop_source& stop = transport::StopOnSignals();
  CLI::App cli{"glocal_" + component + ": runs the " + component +
               " component of a glocal mission as its own process"};
  std::string config_file;
  std::string run_dir;
  MissionOverrides overrides;
  uint64_t seed = 0;
  cli.add_option("--config", config_file, "mission (or run folder config.yaml)")
      ->required()
      ->check(CLI::ExistingFile);
  cli.add_option("--run-dir", run_dir, "run folder for this component's summary");
  cli.add_option("--set", overrides.set, "override a config key: key.path=value")->take_all();
  auto* seed_option = cli.add_option("--seed", seed, "override the mission's seed");
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return cli.exit(e) == 0 ? kExitOk : kExitBadConfig;
  }
  if (*seed_option) overrides.seed = seed;
  spdlog::set_pattern("[%H:%M:%S.%e] [" + component + "] [%l] %v");

  Result<Mission> mission = LoadMission(config_file, overrides, component);
  if (!mission.ok()) {
    spdlog::error("{}", mission.reason());
    return kExitBadConfig;
  }
  const auto components = mission->config.Components();
  if (std::find(components.begin(), components.end(), component) == components.end()) {
    spdlog::error("mission {} has no process for component '{}'", config_file, component);
    return kExitBadConfig;
  }
  spdlog::info("mission '{}' seed {} domain {}", mission->config.name, mission->config.seed,
               transport::DomainFromEnvironment());
  Status status = RunComponent(
      *mission, component, RunOptions{.run_dir = run_dir, .own_process = true}, stop.get_token());
  if (transport::StopSignal() != 0) {
    spdlog::info("stopped by signal {}", transport::StopSignal());
    return 128 + transport::StopSignal();
  }
  if (!status.ok()) {
    spdlog::error("{}", status.reason());
    return kExitFailed;
  }
  spdlog::info("done");
  return kExitOk;
}

}  // namespace glocal::app

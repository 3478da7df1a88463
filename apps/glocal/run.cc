#include "run.h"

#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <map>
#include <thread>

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/spdlog.h>

#include "glocal/app/component.h"
#include "glocal/submaps/persistence.h"
#include "glocal/transport/convert.h"
#include "glocal/transport/lockstep.h"
#include "glocal/transport/shutdown.h"
#include "glocal/transport/subscriber.h"
#include "glocal/transport/topics.h"
#include "glocal_msgs/evaluationPubSubTypes.h"
#include "glocal_msgs/simPubSubTypes.h"
#include "plots.h"
#include "supervisor.h"

namespace glocal::launcher {

namespace {

using SteadyClock = std::chrono::steady_clock;

double SecondsSince(SteadyClock::time_point t) {
  return std::chrono::duration<double>(SteadyClock::now() - t).count();
}

std::string Timestamp() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  localtime_r(&now, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof(buffer), "%Y%m%d-%H%M%S", &tm);
  return buffer;
}

nlohmann::json ReadJson(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) return nullptr;
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    return {{"unreadable", e.what()}};
  }
}

// Watches the clock (and, once an evaluator runs, its progress) from outside the barrier.
class ProgressMonitor {
 public:
  static std::unique_ptr<ProgressMonitor> Create(const app::MissionConfig& mission) {
    auto participant = transport::Participant::Create({.name = "glocal_launcher"});
    if (!participant.ok()) {
      spdlog::warn("no progress display: {}", participant.reason());
      return nullptr;
    }
    auto m = std::unique_ptr<ProgressMonitor>(new ProgressMonitor());
    m->participant_ = std::move(participant).value();
    m->total_s_ = mission.clock.duration_s;
    transport::SubscriberOptions<glocal_msgs::sim::ClockPubSubType> clock;
    clock.endpoint.profile = "glocal_state";
    clock.endpoint.depth = 1;
    clock.endpoint.lockstep = false;
    clock.queue_capacity = 4;
    clock.warn_on_overflow = false;
    auto c = transport::Subscriber<glocal_msgs::sim::ClockPubSubType>::Create(
        *m->participant_, transport::kClockTopic, clock);
    transport::SubscriberOptions<glocal_msgs::evaluation::ProgressPubSubType> progress;
    progress.endpoint.lockstep = false;
    progress.queue_capacity = 16;
    progress.warn_on_overflow = false;
    auto p = transport::Subscriber<glocal_msgs::evaluation::ProgressPubSubType>::Create(
        *m->participant_, topics::kProgress, progress);
    if (!c.ok() || !p.ok()) {
      spdlog::warn("no progress display: {}", c.ok() ? p.reason() : c.reason());
      return nullptr;
    }
    m->clock_ = std::move(c).value();
    m->progress_ = std::move(p).value();
    return m;
  }

  ~ProgressMonitor() {
    clock_.reset();
    progress_.reset();
    participant_.reset();
  }

  // "sim 12.3/30.0 s  12.5x realtime  coverage 41.2 %"
  std::string Line() {
    for (auto& tick : clock_->TakeAll()) {
      sim_s_ = transport::FromWire(tick->time()).seconds();
      if (!started_) {
        started_ = true;
        first_tick_ = SteadyClock::now();
      }
    }
    for (auto& p : progress_->TakeAll()) coverage_ = p->coverage();
    char buffer[160];
    const double wall = started_ ? SecondsSince(first_tick_) : 0.0;
    const double rtf = wall > 0.0 ? sim_s_ / wall : 0.0;
    int n = std::snprintf(buffer, sizeof(buffer), "sim %.1f/%.1f s  %.1fx realtime", sim_s_,
                          total_s_, rtf);
    if (coverage_ >= 0.0 && n > 0) {
      std::snprintf(buffer + n, sizeof(buffer) - static_cast<size_t>(n), "  coverage %.1f %%",
                    100.0 * coverage_);
    }
    return started_ ? buffer : "waiting for every component to join the lockstep barrier";
  }

 private:
  ProgressMonitor() = default;
  std::unique_ptr<transport::Participant> participant_;
  std::unique_ptr<transport::Subscriber<glocal_msgs::sim::ClockPubSubType>> clock_;
  std::unique_ptr<transport::Subscriber<glocal_msgs::evaluation::ProgressPubSubType>> progress_;
  double total_s_ = 0.0;
  double sim_s_ = 0.0;
  double coverage_ = -1.0;
  bool started_ = false;
  SteadyClock::time_point first_tick_;
};

class ProgressPrinter {
 public:
  explicit ProgressPrinter(bool enabled) : enabled_(enabled), tty_(isatty(STDERR_FILENO) != 0) {}
  void Maybe(ProgressMonitor* monitor) {
    if (!enabled_ || monitor == nullptr) return;
    const auto period = tty_ ? std::chrono::milliseconds(500) : std::chrono::seconds(10);
    if (SteadyClock::now() - last_ < period) return;
    last_ = SteadyClock::now();
    const std::string line = monitor->Line();
    if (tty_) {
      std::cerr << "\r\033[K" << line << std::flush;
      dirty_ = true;
    } else {
      std::cerr << line << std::endl;
    }
  }
  void Done() {
    if (dirty_) std::cerr << std::endl;
    dirty_ = false;
  }

 private:
  bool enabled_;
  bool tty_;
  bool dirty_ = false;
  SteadyClock::time_point last_{};
};

struct ProcessRecord {
  app::ProcessConfig config;
  std::vector<std::string> argv;
  std::filesystem::path log;
  pid_t pid = -1;
  bool running = false;
  int restarts = 0;
  std::vector<nlohmann::json> exits;
  std::optional<ExitStatus> last;
};

void StopChildren(std::vector<ProcessRecord>& processes, int signal) {
  for (auto& p : processes) {
    if (p.running) kill(p.pid, signal);
  }
}

// Multi-process mode. Returns the failure reason, empty on success.
std::string SuperviseProcesses(const app::Mission& mission, const std::filesystem::path& run_dir,
                               const RunRequest& request, std::vector<ProcessRecord>& processes,
                               std::vector<int>& crashed_pids, std::stop_token stop) {
  const std::string bin = ExecutableDir().string();
  const std::string config = (run_dir / "config.yaml").string();
  for (const auto& p : mission.config.processes) {
    ProcessRecord r;
    r.config = p;
    r.argv = ComponentCommand(bin, p.component, config, run_dir.string());
    r.log = run_dir / "logs" / (p.component + ".log");
    processes.push_back(std::move(r));
  }
  for (auto& p : processes) {
    Result<pid_t> pid = Spawn(p.argv, p.log);
    if (!pid.ok()) {
      StopChildren(processes, SIGTERM);
      return pid.reason();
    }
    p.pid = *pid;
    p.running = true;
    spdlog::info("started {} (pid {})", p.config.component, p.pid);
  }

  auto monitor = ProgressMonitor::Create(mission.config);
  ProgressPrinter printer(request.show_progress);
  std::string failure;
  bool stopping = false;
  SteadyClock::time_point stop_sent{};
  auto running = [&] {
    return std::any_of(processes.begin(), processes.end(), [](const auto& p) { return p.running; });
  };
  const std::string& owner = mission.config.ClockOwner();
  while (running()) {
    if (stop.stop_requested() && !stopping) {
      printer.Done();
      spdlog::info("stopping: forwarding SIGINT to every component");
      StopChildren(processes, SIGINT);
      stopping = true;
      stop_sent = SteadyClock::now();
    }
    if (stopping && SecondsSince(stop_sent) > 15.0) {
      spdlog::error("components still running 15 s after the stop request: SIGKILL");
      StopChildren(processes, SIGKILL);
      stop_sent = SteadyClock::now() + std::chrono::hours(1);
    }
    while (auto reaped = ReapAny()) {
      auto it = std::find_if(processes.begin(), processes.end(),
                             [&](const auto& p) { return p.running && p.pid == reaped->first; });
      if (it == processes.end()) continue;
      ProcessRecord& p = *it;
      p.running = false;
      p.last = reaped->second;
      p.exits.push_back({{"pid", p.pid}, {"status", reaped->second.Describe()}});
      if (reaped->second.signaled) crashed_pids.push_back(p.pid);
      if (stopping) continue;
      if (reaped->second.ok()) {
        spdlog::info("{} finished", p.config.component);
        continue;
      }
      printer.Done();
      spdlog::error("{} (pid {}) {}", p.config.component, p.pid, reaped->second.Describe());
      if (p.config.on_exit == "restart" && p.restarts < p.config.max_restarts &&
          p.config.component != owner) {
        transport::CleanShmLeftovers({p.pid});
        Result<pid_t> pid = Spawn(p.argv, p.log);
        if (pid.ok()) {
          ++p.restarts;
          p.pid = *pid;
          p.running = true;
          spdlog::warn("restarted {} (pid {}), restart {} of {}", p.config.component, p.pid,
                       p.restarts, p.config.max_restarts);
          continue;
        }
        failure = p.config.component + " could not be restarted: " + pid.reason();
      } else {
        failure =
            p.config.component + " " + reaped->second.Describe() + " (log: " + p.log.string() + ")";
      }
      spdlog::error("ending the run: {}", failure);
      StopChildren(processes, SIGTERM);
      stopping = true;
      stop_sent = SteadyClock::now();
    }
    printer.Maybe(monitor.get());
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  printer.Done();
  monitor.reset();
  return failure;
}

// Single-process mode: every component as a thread; the first failure stops the others.
std::string RunThreads(const app::Mission& mission, const std::filesystem::path& run_dir,
                       const RunRequest& request, std::stop_token stop) {
  std::stop_source all;
  std::stop_callback forward(stop, [&] { all.request_stop(); });
  std::mutex mutex;
  std::string failure;
  std::vector<std::thread> threads;
  std::atomic<size_t> finished{0};
  for (const auto& p : mission.config.processes) {
    threads.emplace_back([&, component = p.component] {
      Status s = app::RunComponent(mission, component, app::RunOptions{.run_dir = run_dir},
                                   all.get_token());
      if (!s.ok()) {
        std::lock_guard<std::mutex> lock(mutex);
        if (failure.empty() && !all.stop_requested()) failure = s.reason();
        all.request_stop();
      }
      finished.fetch_add(1);
    });
  }
  auto monitor = ProgressMonitor::Create(mission.config);
  ProgressPrinter printer(request.show_progress);
  while (finished.load() < threads.size()) {
    printer.Maybe(monitor.get());
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  for (auto& t : threads) t.join();
  printer.Done();
  return failure;
}

}  // namespace

std::vector<std::string> ComponentCommand(const std::string& executable_dir,
                                          const std::string& component,
                                          const std::string& config_file,
                                          const std::string& run_dir) {
  const std::string exe = "glocal_" + component;
  return {executable_dir.empty() ? exe : executable_dir + "/" + exe, "--config", config_file,
          "--run-dir", run_dir};
}

RunOutcome RunMission(const RunRequest& request, std::stop_token stop) {
  RunOutcome outcome;
  app::MissionOverrides overrides = request.overrides;
  if (request.realtime_factor) {
    overrides.set.push_back("clock.mode=realtime");
    overrides.set.push_back("clock.realtime_factor=" + std::to_string(*request.realtime_factor));
  }
  Result<app::Mission> mission = app::LoadMission(request.mission_file, overrides);
  if (!mission.ok()) {
    app::PrintError(mission.reason());
    outcome.exit_code = app::kExitBadConfig;
    return outcome;
  }
  const app::MissionConfig& m = mission->config;
  const std::filesystem::path run_dir =
      request.out.empty() ? std::filesystem::path("runs") /
                                (m.name + "-" + Timestamp() + "-seed" + std::to_string(m.seed))
                          : request.out;
  outcome.run_dir = run_dir;
  if (request.dry_run) {
    for (const auto& p : m.processes) {
      const auto argv = ComponentCommand(ExecutableDir().string(), p.component,
                                         (run_dir / "config.yaml").string(), run_dir.string());
      std::string line;
      for (const auto& a : argv) line += (line.empty() ? "" : " ") + a;
      std::cout << line << "\n";
    }
    return outcome;
  }

  std::filesystem::create_directories(run_dir / "logs");
  // A run starts from nothing. What a run persists (submaps/) is for restarting one of its
  // crashed processes; an earlier run in the same folder must not be resumed by this one, nor
  // its summary pass for this run's.
  std::filesystem::remove_all(run_dir / "components");
  std::filesystem::remove_all(submaps::StoreDir(run_dir));
  std::filesystem::remove(run_dir / "summary.json");
  {
    YAML::Emitter out;
    out << mission->Effective();
    std::ofstream(run_dir / "config.yaml")
        << "# effective config of this run (mission " << request.mission_file.string()
        << " + overrides + defaults)\n"
        << out.c_str() << "\n";
  }
  spdlog::info("mission '{}' seed {} ({} components, {}, {}) -> {}", m.name, m.seed,
               m.processes.size(), request.single_process ? "one process" : "one process each",
               m.clock.mode, run_dir.string());

  const auto started = SteadyClock::now();
  std::vector<ProcessRecord> processes;
  std::vector<int> crashed;
  std::string failure;
  if (request.single_process) {
    auto file_sink = std::make_shared<spdlog::sinks::basic_file_sink_mt>(
        (run_dir / "logs" / "single_process.log").string());
    auto previous = spdlog::default_logger();
    auto logger = std::make_shared<spdlog::logger>("glocal", file_sink);
    spdlog::set_default_logger(logger);
    failure = RunThreads(*mission, run_dir, request, stop);
    spdlog::set_default_logger(previous);
  } else {
    failure = SuperviseProcesses(*mission, run_dir, request, processes, crashed, stop);
  }
  const double wall_s = SecondsSince(started);
  const auto removed = crashed.empty() ? std::vector<std::filesystem::path>{}
                                       : transport::CleanShmLeftovers(crashed);
  for (const auto& f : removed) spdlog::info("removed stale {}", f.string());

  nlohmann::json components = nlohmann::json::object();
  bool components_ok = true;
  for (const auto& p : m.processes) {
    nlohmann::json c = ReadJson(run_dir / "components" / (p.component + ".json"));
    if (c.is_null()) {
      components_ok = false;
      c = {{"ok", false}, {"reason", "wrote no summary"}};
    } else if (!c.value("ok", false)) {
      components_ok = false;
      if (failure.empty()) failure = p.component + ": " + c.value("reason", std::string("failed"));
    }
    components[p.component] = c;
  }
  const bool interrupted = stop.stop_requested();
  if (failure.empty() && !components_ok && !interrupted) failure = "a component did not finish";
  const std::string result = interrupted ? "interrupted" : failure.empty() ? "ok" : "failed";

  const nlohmann::json& clock = components[m.ClockOwner()]["clock"];
  // Integer nanoseconds, as the clock counts: 2497 steps of 0.1 s are 249.7 s, not
  // 249.70000000000002.
  const double sim_s =
      clock.is_object()
          ? static_cast<double>(
                clock.value("steps", uint64_t{0}) *
                static_cast<uint64_t>(SimTime::FromSeconds(m.clock.step_period_s).nanoseconds())) /
                1e9
          : 0.0;
  const double run_wall = clock.is_object() ? clock.value("run_wall_s", 0.0) : 0.0;
  nlohmann::json process_json = nlohmann::json::array();
  for (const auto& p : processes) {
    process_json.push_back({{"component", p.config.component},
                            {"command", p.argv},
                            {"restarts", p.restarts},
                            {"exits", p.exits}});
  }
  // Cost per component: CPU seconds per sim second (the share of a core it needs to keep up with
  // real time) and peak resident memory.
  nlohmann::json cpu = nlohmann::json::object();
  nlohmann::json rss = nlohmann::json::object();
  for (const auto& p : m.processes) {
    const nlohmann::json& r = components[p.component]["resources"];
    if (!r.is_object()) continue;
    cpu[p.component] =
        sim_s > 0.0 ? nlohmann::json(r.value("cpu_s", 0.0) / sim_s) : nlohmann::json();
    rss[p.component] = r.value("peak_rss_mb", 0.0);
  }
  outcome.summary = {
      {"mission", m.name},
      {"mission_file", request.mission_file.string()},
      {"seed", m.seed},
      {"drift", m.drift},
      {"clock_mode", m.clock.mode},
      {"single_process", request.single_process},
      {"command_line", request.command_line},
      {"dds_domain", transport::DomainFromEnvironment()},
      {"result", result},
      {"reason", failure},
      {"wall_s", wall_s},
      {"sim_s", sim_s},
      {"sim_time_s", sim_s},
      {"wall_time_s", wall_s},
      {"realtime_factor", run_wall > 0.0 ? sim_s / run_wall : 0.0},
      {"end_reason", clock.is_object() ? clock.value("end_reason", std::string()) : std::string()},
      {"ended_by", clock.is_object() ? clock.value("ended_by", std::string()) : std::string()},
      {"cpu_core_fraction", cpu},
      {"cpu_scope", request.single_process ? "thread" : "process"},
      {"peak_rss_mb", rss},
      {"processes", process_json},
      {"stale_shm_removed", removed.size()},
      {"components", components},
  };
  // The evaluator's metrics are the run's headline numbers: lift them to the top level.
  for (const auto& p : m.processes) {
    const nlohmann::json& metrics = components[p.component]["node"]["metrics"];
    if (metrics.is_object()) outcome.summary.update(metrics);
  }
  if (std::filesystem::exists(run_dir / "timeseries.csv")) {
    outcome.summary["plots"] = DrawPlots("plot_run.py", run_dir);
  }
  std::ofstream(run_dir / "summary.json") << outcome.summary.dump(2) << "\n";
  if (result == "ok") {
    spdlog::info("run ok: {:.1f} s of sim time in {:.1f} s -> {}/summary.json", sim_s, wall_s,
                 run_dir.string());
    outcome.exit_code = app::kExitOk;
  } else if (interrupted) {
    spdlog::warn("run interrupted after {:.1f} s of sim time", sim_s);
    outcome.exit_code = app::kExitInterrupted;
  } else {
    spdlog::error("run failed: {}", failure);
    outcome.exit_code = app::kExitFailed;
  }
  return outcome;
}

}  // namespace glocal::launcher

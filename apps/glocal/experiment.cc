#include "experiment.h"

#include <algorithm>
#include <cmath>
#include <csignal>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <thread>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "glocal/app/component.h"
#include "glocal/common/yaml_config.h"
#include "glocal/transport/participant.h"
#include "plots.h"
#include "supervisor.h"

namespace glocal::launcher {

void ExperimentConfig::Validate(ConfigErrors& e) const {
  e.Check(!missions.empty(), "missions", missions, "must list at least one mission");
  e.Check(!seeds.empty(), "seeds", seeds, "must list at least one seed");
  std::set<uint64_t> unique(seeds.begin(), seeds.end());
  e.Check(unique.size() == seeds.size(), "seeds", seeds, "must not repeat a seed");
  e.Check(!table.empty() && table.find('/') == std::string::npos, "table", table,
          "must be a file name without '/'");
  e.Check(reference_tolerance_percent > 0.0, "reference_tolerance_percent",
          reference_tolerance_percent, "must be > 0");
}

namespace {

struct Job {
  std::string id;
  std::string mission_name;  // the mission's `name`
  std::filesystem::path mission;
  std::string drift;
  uint64_t seed = 0;
  std::filesystem::path run_dir;
  std::vector<std::string> argv;
  pid_t pid = -1;
  int domain = 0;
  std::optional<ExitStatus> exit;
  YAML::Node effective;  // the run's effective config, as `glocal run` writes it
};

struct MeanStd {
  double mean = 0.0;
  double std = 0.0;  // sample standard deviation (n - 1); 0 for one value
  size_t n = 0;
};

MeanStd Aggregate(const std::vector<double>& v) {
  MeanStd m;
  m.n = v.size();
  if (v.empty()) return m;
  for (double x : v) m.mean += x;
  m.mean /= static_cast<double>(v.size());
  if (v.size() > 1) {
    double ss = 0.0;
    for (double x : v) ss += (x - m.mean) * (x - m.mean);
    m.std = std::sqrt(ss / static_cast<double>(v.size() - 1));
  }
  return m;
}

// A summary value by key; a dotted key reads nested objects ("cpu_core_fraction.planning").
// Null where any part is missing.
nlohmann::json SummaryValue(const nlohmann::json& summary, const std::string& key) {
  const nlohmann::json* node = &summary;
  size_t begin = 0;
  while (true) {
    const size_t dot = key.find('.', begin);
    const std::string part = key.substr(begin, dot == std::string::npos ? dot : dot - begin);
    if (!node->is_object() || !node->contains(part)) return nlohmann::json();
    node = &(*node)[part];
    if (dot == std::string::npos) return *node;
    begin = dot + 1;
  }
}

// The metric table: per group and metric, mean +- std over the runs that have the value (runs
// where it is null, e.g. a drift that was never reached, are counted as missing), beside the
// reference when there is one.
nlohmann::json MetricTable(
    const ExperimentConfig& config,
    const std::map<std::string, std::vector<const nlohmann::json*>>& groups) {
  nlohmann::json table = nlohmann::json::object();
  for (const auto& [group, members] : groups) {
    const std::string drift = (*members.front())["drift"].get<std::string>();
    nlohmann::json row = nlohmann::json::object();
    for (const auto& metric : config.metrics) {
      std::vector<double> values;
      for (const auto* r : members) {
        const nlohmann::json v = SummaryValue((*r)["summary"], metric);
        if (v.is_number()) values.push_back(v.get<double>());
        if (v.is_boolean()) values.push_back(v.get<bool>() ? 1.0 : 0.0);
      }
      const MeanStd m = Aggregate(values);
      nlohmann::json cell = {{"mean", m.n ? nlohmann::json(m.mean) : nlohmann::json()},
                             {"std", m.n ? nlohmann::json(m.std) : nlohmann::json()},
                             {"n", m.n},
                             {"missing", members.size() - m.n}};
      for (const auto& ref : config.reference) {
        if (ref.drift != drift || ref.metric != metric) continue;
        const double deviation =
            m.n && ref.mean != 0.0 ? 100.0 * (m.mean - ref.mean) / ref.mean : 0.0;
        cell["reference"] = {{"mean", ref.mean}, {"std", ref.std}, {"source", ref.source}};
        cell["deviation_percent"] = m.n ? nlohmann::json(deviation) : nlohmann::json();
        cell["agrees"] = m.n > 0 && std::abs(deviation) <= config.reference_tolerance_percent;
      }
      row[metric] = cell;
    }
    table[group] = row;
  }
  return table;
}

std::string Markdown(const ExperimentConfig& config, const nlohmann::json& table) {
  auto number = [](const nlohmann::json& v) {
    return v.is_number() ? fmt::format("{:.3g}", v.get<double>()) : std::string("–");
  };
  std::string out = "# " + config.name + "\n\nmean ± std over seeds (n = runs with a value)";
  if (!config.reference.empty()) {
    out += fmt::format("; reference beside it, agreement = mean within ±{:.0f} %",
                       config.reference_tolerance_percent);
  }
  out += "\n\n| group | metric | mean ± std | n | reference | deviation | agrees |\n";
  out += "|---|---|---|---|---|---|---|\n";
  for (const auto& [group, row] : table.items()) {
    for (const auto& metric : config.metrics) {
      const nlohmann::json& c = row[metric];
      std::string ref = "", dev = "", agrees = "";
      if (c.contains("reference")) {
        ref = number(c["reference"]["mean"]) + " ± " + number(c["reference"]["std"]);
        dev = c["deviation_percent"].is_number()
                  ? fmt::format("{:+.0f} %", c["deviation_percent"].get<double>())
                  : "–";
        agrees = c["agrees"].get<bool>() ? "yes" : "**no**";
      }
      out +=
          fmt::format("| {} | {} | {} ± {} | {} | {} | {} | {} |\n", group, metric,
                      number(c["mean"]), number(c["std"]), c["n"].get<size_t>(), ref, dev, agrees);
    }
  }
  return out;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Scalar leaves of a JSON tree as dotted keys ("components.relay_sink.node.hash").
void Flatten(const nlohmann::json& j, const std::string& prefix,
             std::map<std::string, std::string>& out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      Flatten(it.value(), prefix.empty() ? it.key() : prefix + "." + it.key(), out);
    }
  } else if (j.is_string()) {
    out[prefix] = j.get<std::string>();
  } else if (j.is_number() || j.is_boolean()) {
    out[prefix] = j.dump();
  }
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// The same document, whatever the style it was written in (block or flow, quoted or not).
bool SameYaml(const YAML::Node& a, const YAML::Node& b) {
  if (a.Type() != b.Type()) return false;
  switch (a.Type()) {
    case YAML::NodeType::Scalar:
      return a.Scalar() == b.Scalar();
    case YAML::NodeType::Sequence:
      if (a.size() != b.size()) return false;
      for (size_t i = 0; i < a.size(); ++i) {
        if (!SameYaml(a[i], b[i])) return false;
      }
      return true;
    case YAML::NodeType::Map:
      if (a.size() != b.size()) return false;
      for (const auto& entry : a) {
        const YAML::Node other = b[entry.first.Scalar()];
        if (!other.IsDefined() || !SameYaml(entry.second, other)) return false;
      }
      return true;
    default:
      return true;  // both null or undefined
  }
}

// Why the job's folder already holds its finished run (empty: it does not): a summary.json
// with result ok, written by a run of the same effective config.
std::string Finished(const Job& job) {
  std::ifstream in(job.run_dir / "summary.json");
  if (!in) return "";
  nlohmann::json summary;
  try {
    summary = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception&) {
    return "";
  }
  if (!summary.is_object() || summary.value("result", "") != "ok") return "";
  Result<YAML::Node> config = LoadYamlFile(job.run_dir / "config.yaml");
  if (!config.ok() || !SameYaml(*config, job.effective)) return "";
  return "finished earlier with the same config: " + summary.value("end_reason", "");
}

}  // namespace

int RunExperiment(const ExperimentRequest& request, std::stop_token stop) {
  Result<YAML::Node> root = LoadYamlFile(request.file);
  if (!root.ok()) {
    app::PrintError(root.reason());
    return app::kExitBadConfig;
  }
  Result<ExperimentConfig> config = ConfigFromYaml<ExperimentConfig>(*root);
  if (!config.ok()) {
    app::PrintError("experiment " + request.file.string() + ": " + config.reason());
    return app::kExitBadConfig;
  }
  if (request.jobs < 1) {
    std::cerr << "--jobs " << request.jobs << ": must be >= 1\n";
    return app::kExitBadConfig;
  }
  // Every mission must load before anything runs: a typo in the last one must not surface
  // after an hour of runs.
  const auto base = request.file.parent_path();
  std::vector<Job> jobs;
  const std::vector<std::string> drifts =
      config->drifts.empty() ? std::vector<std::string>{""} : config->drifts;
  for (const auto& mission_name : config->missions) {
    const std::filesystem::path mission = std::filesystem::path(mission_name).is_absolute()
                                              ? std::filesystem::path(mission_name)
                                              : base / mission_name;
    for (const auto& drift : drifts) {
      app::MissionOverrides check{.set = config->set};
      if (!drift.empty()) check.drift = drift;
      Result<app::Mission> loaded = app::LoadMission(mission, check);
      if (!loaded.ok()) {
        app::PrintError(loaded.reason());
        return app::kExitBadConfig;
      }
      for (uint64_t seed : config->seeds) {
        Job job;
        job.mission_name = loaded->config.name;
        job.mission = mission;
        job.drift = drift.empty() ? loaded->config.drift : drift;
        job.seed = seed;
        job.id = loaded->config.name + "-" + job.drift + "-seed" + std::to_string(seed);
        job.run_dir = request.out / "runs" / job.id;
        job.argv = {(ExecutableDir() / "glocal").string(),
                    "run",
                    mission.string(),
                    "--seed",
                    std::to_string(seed),
                    "--out",
                    job.run_dir.string(),
                    "--no-progress"};
        if (!drift.empty()) job.argv.insert(job.argv.end(), {"--drift", drift});
        for (const auto& s : config->set) job.argv.insert(job.argv.end(), {"--set", s});
        if (config->single_process) job.argv.push_back("--single-process");
        if (request.resume) {
          app::MissionOverrides overrides = check;
          overrides.seed = seed;
          Result<app::Mission> effective = app::LoadMission(mission, overrides);
          if (!effective.ok()) {
            app::PrintError(effective.reason());
            return app::kExitBadConfig;
          }
          job.effective = effective->Effective();
        }
        jobs.push_back(std::move(job));
      }
    }
  }
  std::filesystem::create_directories(request.out / "runs");
  spdlog::info("experiment '{}': {} runs, {} at a time -> {}", config->name, jobs.size(),
               request.jobs, request.out.string());

  // Each concurrent job gets its own DDS domain so runs never see each other.
  const int base_domain = transport::DomainFromEnvironment();
  std::vector<int> free_domains;
  for (int slot = 0; slot < request.jobs; ++slot)
    free_domains.push_back((base_domain + 1 + slot) % 233);
  size_t next = 0;
  size_t done = 0;
  std::vector<Job*> running;
  bool interrupted = false;
  while (done < jobs.size()) {
    if (stop.stop_requested() && !interrupted) {
      interrupted = true;
      for (Job* j : running) kill(j->pid, SIGINT);
      next = jobs.size();
    }
    while (!interrupted && next < jobs.size() && !free_domains.empty()) {
      Job& job = jobs[next++];
      if (request.resume) {
        if (const std::string why = Finished(job); !why.empty()) {
          spdlog::info("[{}/{}] {}: kept ({})", next, jobs.size(), job.id, why);
          job.exit = ExitStatus{.signaled = false, .code = app::kExitOk, .signal = 0};
          ++done;
          continue;
        }
      }
      job.domain = free_domains.back();
      free_domains.pop_back();
      std::filesystem::create_directories(job.run_dir);
      setenv("GLOCAL_DDS_DOMAIN", std::to_string(job.domain).c_str(), 1);
      Result<pid_t> pid = Spawn(job.argv, request.out / "runs" / (job.id + ".log"));
      setenv("GLOCAL_DDS_DOMAIN", std::to_string(base_domain).c_str(), 1);
      if (!pid.ok()) {
        spdlog::error("{}: {}", job.id, pid.reason());
        job.exit = ExitStatus{.signaled = false, .code = app::kExitFailed, .signal = 0};
        free_domains.push_back(job.domain);
        ++done;
        continue;
      }
      job.pid = *pid;
      running.push_back(&job);
      spdlog::info("[{}/{}] {} (domain {})", next, jobs.size(), job.id, job.domain);
    }
    if (interrupted && running.empty()) break;
    while (auto reaped = ReapAny()) {
      auto it = std::find_if(running.begin(), running.end(),
                             [&](Job* j) { return j->pid == reaped->first; });
      if (it == running.end()) continue;
      (*it)->exit = reaped->second;
      spdlog::info("{}: {}", (*it)->id, reaped->second.ok() ? "ok" : reaped->second.Describe());
      free_domains.push_back((*it)->domain);
      running.erase(it);
      ++done;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }

  // Aggregate.
  nlohmann::json runs = nlohmann::json::array();
  std::map<std::string, std::vector<const nlohmann::json*>> by_group;
  std::vector<std::map<std::string, std::string>> rows;
  std::set<std::string> columns;
  for (const Job& job : jobs) {
    nlohmann::json summary;
    if (std::ifstream in(job.run_dir / "summary.json"); in) {
      try {
        summary = nlohmann::json::parse(in);
      } catch (const nlohmann::json::exception&) {
      }
    }
    nlohmann::json run = {
        {"id", job.id},
        {"mission", job.mission_name},
        {"mission_file", job.mission.string()},
        {"drift", job.drift},
        {"seed", job.seed},
        {"run_dir", job.run_dir.string()},
        {"exit", job.exit ? job.exit->Describe() : "not run"},
        {"result", summary.is_object() ? summary.value("result", "failed") : "not run"},
        {"summary", summary}};
    runs.push_back(run);
    std::map<std::string, std::string> row;
    Flatten(run, "", row);
    for (const auto& [k, v] : row) columns.insert(k);
    rows.push_back(std::move(row));
  }
  nlohmann::json groups = nlohmann::json::object();
  // Runs that were not run (an interrupted experiment) have no summary; they count in their
  // group as not ok.
  for (const auto& run : runs) {
    by_group[run["mission"].get<std::string>() + "/" + run["drift"].get<std::string>()].push_back(
        &run);
  }
  int failed = 0;
  for (const auto& [group, members] : by_group) {
    std::vector<double> wall, rtf;
    int ok = 0;
    for (const auto* r : members) {
      if ((*r)["result"] == "ok") {
        ++ok;
        wall.push_back((*r)["summary"].value("wall_s", 0.0));
        rtf.push_back((*r)["summary"].value("realtime_factor", 0.0));
      }
    }
    failed += static_cast<int>(members.size()) - ok;
    groups[group] = {{"runs", members.size()},
                     {"ok", ok},
                     {"median_wall_s", Median(wall)},
                     {"median_realtime_factor", Median(rtf)}};
  }
  const nlohmann::json experiment = {{"experiment", config->name}, {"file", request.file.string()},
                                     {"jobs", request.jobs},       {"interrupted", interrupted},
                                     {"groups", groups},           {"runs", runs}};
  std::ofstream(request.out / "experiment.json") << experiment.dump(2) << "\n";
  std::ofstream csv(request.out / "runs.csv");
  bool first = true;
  for (const auto& c : columns) {
    csv << (first ? "" : ",") << CsvField(c);
    first = false;
  }
  csv << "\n";
  for (const auto& row : rows) {
    first = true;
    for (const auto& c : columns) {
      auto it = row.find(c);
      csv << (first ? "" : ",") << (it == row.end() ? "" : CsvField(it->second));
      first = false;
    }
    csv << "\n";
  }
  const nlohmann::json table = MetricTable(*config, by_group);
  std::ofstream(request.out / (config->table + ".json")) << table.dump(2) << "\n";
  std::ofstream(request.out / (config->table + ".md")) << Markdown(*config, table);
  spdlog::info("metric table: {}", (request.out / (config->table + ".md")).string());
  if (!rows.empty() && std::filesystem::exists(jobs.front().run_dir / "timeseries.csv")) {
    (void)DrawPlots("plot_experiment.py", request.out);
  }
  for (const auto& [group, g] : groups.items()) {
    spdlog::info("{}: {}/{} ok, median wall {:.2f} s, median {:.1f}x realtime", group,
                 g["ok"].get<int>(), g["runs"].get<size_t>(), g["median_wall_s"].get<double>(),
                 g["median_realtime_factor"].get<double>());
  }
  if (interrupted) return app::kExitInterrupted;
  return failed == 0 ? app::kExitOk : app::kExitFailed;
}

}  // namespace glocal::launcher

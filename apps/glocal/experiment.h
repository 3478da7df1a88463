#pragma once

#include <cstdint>
#include <filesystem>
#include <stop_token>
#include <string>
#include <vector>

#include "glocal/common/config.h"

namespace glocal::launcher {

// A published value to compare an aggregated metric with (e.g. the paper's drift table).
struct ReferenceValue {
  std::string drift;   // the group's drift level
  std::string metric;  // a key of summary.json
  double mean = 0.0;
  double std = 0.0;
  std::string source;  // where the number comes from

  template <class V>
  void VisitFields(V& v) {
    v("drift", drift, "drift level of the runs compared");
    v("metric", metric, "summary.json key compared");
    v("mean", mean, "reference mean");
    v("std", std, "reference standard deviation");
    v("source", source, "where the reference comes from");
  }
  void Validate(ConfigErrors& e) const {
    e.Check(!drift.empty(), "drift", drift, "must name a drift level");
    e.Check(!metric.empty(), "metric", metric, "must name a summary.json key");
  }
};

// An experiment file: missions x drift levels x seeds, each run by its own `glocal run`.
struct ExperimentConfig {
  std::string name = "experiment";
  std::vector<std::string> missions;  // relative to the experiment file's folder, or absolute
  std::vector<uint64_t> seeds = {1};
  std::vector<std::string> drifts;  // empty: each mission's own drift level
  std::vector<std::string> set;     // key.path=value overrides for every run
  bool single_process = false;
  // summary.json keys aggregated per (mission, drift) group as mean +- std into <table>.json
  // and <table>.md; a dotted key reads a nested value (cpu_core_fraction.planning).
  std::vector<std::string> metrics = {"coverage_percent",
                                      "coverage_reachable_percent",
                                      "t50_s",
                                      "t90_s",
                                      "distance_m",
                                      "drift_position_m_per_100m",
                                      "drift_yaw_deg_per_100m",
                                      "collided",
                                      "finished"};
  std::string table = "table";
  std::vector<ReferenceValue> reference;
  double reference_tolerance_percent = 25.0;  // a mean within this of the reference "agrees"

  template <class V>
  void VisitFields(V& v) {
    v("name", name, "experiment name");
    v("missions", missions, "mission files (relative to this file's folder)");
    v("seeds", seeds, "seeds; every mission runs once per seed and drift level");
    v("drifts", drifts, "drift levels (empty: the missions' own)");
    v("set", set, "overrides applied to every run (key.path=value)");
    v("single_process", single_process, "run each mission's components as threads of one process");
    v("metrics", metrics,
      "summary.json keys aggregated as mean +- std per mission and drift level");
    v("table", table, "name of the aggregated table files (<table>.json, <table>.md)");
    v("reference", reference, "published values the aggregated means are compared with");
    v("reference_tolerance_percent", reference_tolerance_percent,
      "relative deviation from a reference mean that still agrees");
  }
  void Validate(ConfigErrors& e) const;
};

struct ExperimentRequest {
  std::filesystem::path file;
  std::filesystem::path out;
  int jobs = 1;
  // Keep the runs an earlier call already finished into `out` (summary.json with result ok
  // and the same effective config); run the rest afresh.
  bool resume = false;
};

// Runs every (mission, drift, seed) — sequentially, or `jobs` at a time, each job on its own
// DDS domain — then writes out/experiment.json (every run's summary, plus per-mission
// aggregates: runs ok, median wall time and real-time factor) and out/runs.csv, the metric
// table (mean +- std per group, beside the references) as out/<table>.json and .md, and the
// coverage curves (mean +- std over seeds) as PNG.
int RunExperiment(const ExperimentRequest& request, std::stop_token stop);

}  // namespace glocal::launcher

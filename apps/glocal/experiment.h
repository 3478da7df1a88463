#pragma once

#include <cstdint>
#include <filesystem>
#include <stop_token>
#include <string>
#include <vector>

#include "glocal/common/config.h"

namespace glocal::launcher {

// An experiment file: missions x drift levels x seeds, each run by its own `glocal run`.
struct ExperimentConfig {
  std::string name = "experiment";
  std::vector<std::string> missions;  // relative to the experiment file's folder, or absolute
  std::vector<uint64_t> seeds = {1};
  std::vector<std::string> drifts;    // empty: each mission's own drift level
  std::vector<std::string> set;       // key.path=value overrides for every run
  bool single_process = false;

  template <class V>
  void VisitFields(V& v) {
    v("name", name, "experiment name");
    v("missions", missions, "mission files (relative to this file's folder)");
    v("seeds", seeds, "seeds; every mission runs once per seed and drift level");
    v("drifts", drifts, "drift levels (empty: the missions' own)");
    v("set", set, "overrides applied to every run (key.path=value)");
    v("single_process", single_process, "run each mission's components as threads of one process");
  }
  void Validate(ConfigErrors& e) const;
};

struct ExperimentRequest {
  std::filesystem::path file;
  std::filesystem::path out;
  int jobs = 1;
};

// Runs every (mission, drift, seed) — sequentially, or `jobs` at a time, each job on its own
// DDS domain — then writes out/experiment.json (every run's summary, plus per-mission
// aggregates: runs ok, median wall time and real-time factor) and out/runs.csv.
int RunExperiment(const ExperimentRequest& request, std::stop_token stop);

}  // namespace glocal::launcher

#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace glocal::launcher {

// Runs one of the evaluation's plot scripts (matplotlib) on a run or experiment folder. Plots
// are a view, not a result: a failure is reported in the returned record ({"error": ...}) and
// logged, and never fails the run. On success: {"files": [the PNGs in the folder]}.
nlohmann::json DrawPlots(const std::string& script, const std::filesystem::path& dir);

}  // namespace glocal::launcher

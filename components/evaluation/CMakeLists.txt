# Pure core: ground-truth coverage, reachable free space, drift metrics, run record.
add_library(glocal_evaluation
  src/coverage.cc
  src/evaluator.cc
  src/grid.cc
  src/reachable.cc
  src/run_record.cc
  src/trajectory.cc)
target_include_directories(glocal_evaluation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(glocal_evaluation
  PUBLIC glocal_common glocal_world Eigen3::Eigen
  PRIVATE nlohmann_json::nlohmann_json)
glocal_target_options(glocal_evaluation)

# Where tests and the launcher find plot_run.py and plot_experiment.py.
set(GLOCAL_EVALUATION_SCRIPTS_DIR ${CMAKE_CURRENT_SOURCE_DIR}/scripts CACHE INTERNAL "")

add_subdirectory(node)

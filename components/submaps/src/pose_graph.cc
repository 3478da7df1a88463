#include "glocal/submaps/pose_graph.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>

#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>
#include <ceres/types.h>
#include <Eigen/Cholesky>

#include "glocal/submaps/registration_cost.h"

namespace glocal::submaps {

namespace {

using Parameters = std::array<double, kPoseParameters>;

void CheckDiagonal(ConfigErrors& e, std::string_view field, const std::vector<double>& diagonal) {
  if (diagonal.size() != 4) {
    e.Check(false, field, diagonal, "must have 4 entries: x, y, z, yaw");
    return;
  }
  for (size_t i = 0; i < diagonal.size(); ++i) {
    e.Check(std::isfinite(diagonal[i]) && diagonal[i] > 0.0,
            std::string(field) + "[" + std::to_string(i) + "]", diagonal[i],
            "must be finite and > 0");
  }
}

Eigen::Matrix4d DiagonalMatrix(const std::vector<double>& diagonal) {
  if (diagonal.size() != 4) Die("PoseGraphConfig: an information diagonal needs 4 entries");
  return Eigen::Vector4d(diagonal[0], diagonal[1], diagonal[2], diagonal[3]).asDiagonal();
}

Parameters ToParameters(const Pose4Dof& pose) {
  return {pose.position().x(), pose.position().y(), pose.position().z(), pose.yaw()};
}

Pose4Dof FromParameters(const Parameters& p) {
  return Pose4Dof(Eigen::Vector3d(p[0], p[1], p[2]), p[3]);
}

bool IsFinite(const Pose4Dof& pose) {
  return pose.position().allFinite() && std::isfinite(pose.yaw());
}

std::string IdText(uint32_t id) { return "submap " + std::to_string(id); }

// The registration points of reference -> reading: evenly spread over the reference's
// isosurface points that land in the reading submap's observed bounds (grown by the margin) at
// the given estimates. Points elsewhere could only give "no correspondence"; the even stride
// over the fixed surface order makes the choice a pure function of the estimates.
std::vector<RegistrationPoint> SampleRegistrationPoints(const ProcessedSubmap& reference,
                                                        const ProcessedSubmap& reading,
                                                        const Pose4Dof& T_I_ref,
                                                        const Pose4Dof& T_I_read,
                                                        const PoseGraphRegistrationConfig& config) {
  if (reading.observed_bounds_M.isEmpty() || reference.surface_M.empty()) return {};
  Eigen::AlignedBox3d bounds = reading.observed_bounds_M.cast<double>();
  const Eigen::Vector3d margin = Eigen::Vector3d::Constant(config.overlap_margin_m);
  bounds.min() -= margin;
  bounds.max() += margin;
  const Transform T_read_ref = (T_I_read.Inverse() * T_I_ref).ToTransform();
  const Eigen::Matrix3d R = T_read_ref.linear();
  const Eigen::Vector3d t = T_read_ref.translation();
  std::vector<size_t> candidates;
  for (size_t i = 0; i < reference.surface_M.size(); ++i) {
    if (bounds.contains(R * reference.surface_M[i].cast<double>() + t)) candidates.push_back(i);
  }
  const size_t wanted = static_cast<size_t>(
      std::ceil(config.sampling_ratio * static_cast<double>(reference.surface_M.size())));
  const size_t count =
      std::min({wanted, static_cast<size_t>(config.max_points_per_edge), candidates.size()});
  if (reference.surface_normals_M.size() != reference.surface_M.size()) {
    Die("pose graph: submap " + std::to_string(reference.id()) + " has " +
        std::to_string(reference.surface_normals_M.size()) + " surface normals for " +
        std::to_string(reference.surface_M.size()) + " surface points");
  }
  std::vector<RegistrationPoint> points;
  points.reserve(count);
  for (size_t k = 0; k < count; ++k) {
    const size_t i = candidates[k * candidates.size() / count];
    // A point whose own TSDF has no normal there cannot pass the normal test; it is dropped.
    if (const std::optional<Eigen::Vector3d>& normal = reference.surface_normals_M[i]) {
      points.push_back({.p_ref = reference.surface_M[i].cast<double>(), .normal_ref = *normal});
    }
  }
  return points;
}

std::unique_ptr<ceres::LossFunction> PointLoss(const PoseGraphRegistrationConfig& config) {
  if (config.robust_loss == "huber") {
    return std::make_unique<ceres::HuberLoss>(config.robust_loss_scale_m);
  }
  if (config.robust_loss == "cauchy") {
    return std::make_unique<ceres::CauchyLoss>(config.robust_loss_scale_m);
  }
  Die("PoseGraph: unknown registration robust_loss '" + config.robust_loss + "'");
}

}  // namespace

void PoseGraphRegistrationConfig::Validate(ConfigErrors& e) const {
  e.Check(std::isfinite(sampling_ratio) && sampling_ratio > 0.0 && sampling_ratio <= 1.0,
          "sampling_ratio", sampling_ratio, "must be in (0, 1]");
  e.Check(max_points_per_edge >= 1, "max_points_per_edge", max_points_per_edge, "must be >= 1");
  e.Check(std::isfinite(overlap_margin_m) && overlap_margin_m >= 0.0, "overlap_margin_m",
          overlap_margin_m, "must be finite and >= 0");
  e.CheckOneOf("robust_loss", robust_loss, {"huber", "cauchy"});
  e.Check(std::isfinite(robust_loss_scale_m) && robust_loss_scale_m > 0.0, "robust_loss_scale_m",
          robust_loss_scale_m, "must be finite and > 0");
  e.Check(std::isfinite(min_normal_cos) && min_normal_cos >= -1.0 && min_normal_cos <= 1.0,
          "min_normal_cos", min_normal_cos, "must be in [-1, 1]");
  e.Check(min_correspondences >= 1, "min_correspondences", min_correspondences, "must be >= 1");
  e.Check(window_submaps >= 0, "window_submaps", window_submaps, "must be >= 0 (0: all pairs)");
  CheckDiagonal(e, "frozen_information", frozen_information);
  e.Check(min_correspondences <= max_points_per_edge, "min_correspondences", min_correspondences,
          "must be <= max_points_per_edge (" + std::to_string(max_points_per_edge) + ")");
}

void PoseGraphSolverConfig::Validate(ConfigErrors& e) const {
  e.Check(max_iterations >= 1, "max_iterations", max_iterations, "must be >= 1");
  e.Check(std::isfinite(max_time_s) && max_time_s > 0.0, "max_time_s", max_time_s,
          "must be finite and > 0");
  e.Check(num_threads >= 1, "num_threads", num_threads, "must be >= 1");
  e.Check(std::isfinite(function_tolerance) && function_tolerance >= 0.0, "function_tolerance",
          function_tolerance, "must be finite and >= 0");
  e.Check(std::isfinite(parameter_tolerance) && parameter_tolerance >= 0.0, "parameter_tolerance",
          parameter_tolerance, "must be finite and >= 0");
  e.Check(std::isfinite(gradient_tolerance) && gradient_tolerance >= 0.0, "gradient_tolerance",
          gradient_tolerance, "must be finite and >= 0");
  e.CheckOneOf("linear_solver", linear_solver, {"sparse_normal_cholesky", "sparse_schur"});
  // Both sparse solvers need a sparse library in the Ceres build (Debian's has SuiteSparse).
  e.Check(ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE), "linear_solver",
          linear_solver, "needs Ceres built with SuiteSparse");
}

void PoseGraphConfig::Validate(ConfigErrors& e) const {
  CheckDiagonal(e, "odometry_information", odometry_information);
  CheckDiagonal(e, "loop_closure_information", loop_closure_information);
  e.Check(std::isfinite(loop_closure_loss_scale_sigmas) && loop_closure_loss_scale_sigmas > 0.0,
          "loop_closure_loss_scale_sigmas", loop_closure_loss_scale_sigmas,
          "must be finite and > 0");
  e.Check(
      std::isfinite(pre_optimization_loss_scale_sigmas) && pre_optimization_loss_scale_sigmas > 0.0,
      "pre_optimization_loss_scale_sigmas", pre_optimization_loss_scale_sigmas,
      "must be finite and > 0");
}

Eigen::Matrix4d PoseGraphConfig::OdometryInformation() const {
  return DiagonalMatrix(odometry_information);
}

Eigen::Matrix4d PoseGraphConfig::LoopClosureInformation() const {
  return DiagonalMatrix(loop_closure_information);
}

std::string_view ToString(Termination termination) {
  switch (termination) {
    case Termination::kConverged:
      return "converged";
    case Termination::kMaxIterations:
      return "max iterations";
    case Termination::kTimeCap:
      return "time cap";
    case Termination::kFailed:
      return "failed";
    case Termination::kNothingToOptimize:
      return "nothing to optimize";
  }
  return "unknown";
}

PoseGraph::PoseGraph(const PoseGraphConfig& config) : config_(config) {
  const ConfigErrors errors = ValidateConfig(config, "pose_graph");
  if (!errors.ok()) Die("invalid PoseGraphConfig:\n" + errors.ToString());
}

Status PoseGraph::AddSubmap(const ProcessedSubmap& submap) {
  const uint32_t id = submap.id();
  if (!nodes_.empty() && id <= nodes_.rbegin()->first) {
    return Error{"pose graph: " + IdText(id) + " is not after the newest node (" +
                 IdText(nodes_.rbegin()->first) + "); ids must increase"};
  }
  const Pose4Dof& T_O_M = submap.submap.T_O_M;
  if (!IsFinite(T_O_M)) return Error{"pose graph: " + IdText(id) + " has a non-finite pose"};
  Node node{.submap = &submap, .T_O_M_odometry = T_O_M, .T_I_M = T_O_M};
  if (!nodes_.empty()) {
    const Node& prev = nodes_.rbegin()->second;
    node.T_I_M = prev.T_I_M * (prev.T_O_M_odometry.Inverse() * T_O_M);
  }
  nodes_.emplace(id, node);
  ++version_;
  return Status::Ok();
}

Status PoseGraph::CheckLoopClosure(const RelativePoseEdge& edge) const {
  const std::string what = "loop closure " + IdText(edge.id_a) + " -> " + IdText(edge.id_b);
  if (!nodes_.contains(edge.id_a)) return Error{what + ": unknown " + IdText(edge.id_a)};
  if (!nodes_.contains(edge.id_b)) return Error{what + ": unknown " + IdText(edge.id_b)};
  if (edge.id_a == edge.id_b) return Error{what + ": both ends are the same submap"};
  if (!IsFinite(edge.T_a_b)) return Error{what + ": non-finite relative pose"};
  const Eigen::Matrix4d& info = edge.information;
  if (!info.allFinite()) return Error{what + ": non-finite information matrix"};
  const double scale = std::max(1.0, info.cwiseAbs().maxCoeff());
  if ((info - info.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) {
    return Error{what + ": information matrix is not symmetric"};
  }
  if (Eigen::LLT<Eigen::Matrix4d>(info).info() != Eigen::Success) {
    return Error{what + ": information matrix is not positive definite"};
  }
  return Status::Ok();
}

Status PoseGraph::AddLoopClosure(const RelativePoseEdge& edge) {
  if (Status status = CheckLoopClosure(edge); !status.ok()) return status;
  loop_closures_.push_back(edge);
  return Status::Ok();
}

Status PoseGraph::SetRegistrationPairs(std::vector<std::pair<uint32_t, uint32_t>> pairs) {
  for (auto& [a, b] : pairs) {
    if (!nodes_.contains(a) || !nodes_.contains(b)) {
      return Error{"registration pair (" + std::to_string(a) + ", " + std::to_string(b) +
                   "): unknown " + IdText(nodes_.contains(a) ? b : a)};
    }
    if (a == b) return Error{"registration pair of " + IdText(a) + " with itself"};
    if (a > b) std::swap(a, b);
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  registration_pairs_ = std::move(pairs);
  return Status::Ok();
}

SolveReport PoseGraph::Solve(std::map<uint32_t, Parameters>& parameters, uint32_t registered_from,
                             double loop_closure_loss_scale) const {
  SolveReport report;
  const auto build_start = std::chrono::steady_clock::now();
  ceres::Problem::Options problem_options;
  // One manifold object serves every node; it outlives the problem.
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  YawWrapManifold manifold;
  ceres::Problem problem(problem_options);

  for (auto& [id, p] : parameters) {
    problem.AddParameterBlock(p.data(), kPoseParameters, &manifold);
  }
  // The first node defines the graph frame.
  problem.SetParameterBlockConstant(parameters.begin()->second.data());

  const Eigen::Matrix4d odometry_information = config_.OdometryInformation();
  for (auto it = std::next(nodes_.begin()); it != nodes_.end(); ++it) {
    const Node& prev = std::prev(it)->second;
    const Pose4Dof measurement = prev.T_O_M_odometry.Inverse() * it->second.T_O_M_odometry;
    problem.AddResidualBlock(new RelativePoseCost(measurement, odometry_information), nullptr,
                             parameters.at(std::prev(it)->first).data(),
                             parameters.at(it->first).data());
    ++report.edges.odometry;
  }

  for (const RelativePoseEdge& edge : loop_closures_) {
    problem.AddResidualBlock(new RelativePoseCost(edge.T_a_b, edge.information),
                             new ceres::CauchyLoss(loop_closure_loss_scale),
                             parameters.at(edge.id_a).data(), parameters.at(edge.id_b).data());
    ++report.edges.loop_closures;
  }

  if (config_.registration.enabled) {
    const Eigen::Matrix4d frozen_information =
        DiagonalMatrix(config_.registration.frozen_information);
    for (const auto& [a, b] : registration_pairs_) {
      Parameters& p_a = parameters.at(a);
      Parameters& p_b = parameters.at(b);
      if (b < registered_from) {  // a < b
        const Pose4Dof T_a_b = FromParameters(p_a).Inverse() * FromParameters(p_b);
        problem.AddResidualBlock(new RelativePoseCost(T_a_b, frozen_information), nullptr,
                                 p_a.data(), p_b.data());
        ++report.edges.frozen_pairs;
        continue;
      }
      ++report.edges.registration_pairs;
      for (const auto& [ref, read] : {std::pair{a, b}, std::pair{b, a}}) {
        Parameters& p_ref = parameters.at(ref);
        Parameters& p_read = parameters.at(read);
        const voxel::DistanceLayer& reading = nodes_.at(read).submap->distances;
        std::vector<RegistrationPoint> points = CorrespondingPoints(
            SampleRegistrationPoints(*nodes_.at(ref).submap, *nodes_.at(read).submap,
                                     FromParameters(p_ref), FromParameters(p_read),
                                     config_.registration),
            reading, config_.registration.min_normal_cos, p_ref.data(), p_read.data());
        if (points.size() < static_cast<size_t>(config_.registration.min_correspondences)) {
          ++report.edges.registration_skipped;
          continue;
        }
        auto cost = std::make_unique<RegistrationCost>(std::move(points), reading,
                                                       PointLoss(config_.registration));
        report.edges.registration_points += static_cast<int64_t>(cost->num_points());
        ++report.edges.registration_blocks;
        problem.AddResidualBlock(cost.release(), nullptr, p_ref.data(), p_read.data());
      }
    }
  }

  report.build_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - build_start).count();

  ceres::Solver::Options options;
  options.linear_solver_type = config_.solver.linear_solver == "sparse_schur"
                                   ? ceres::SPARSE_SCHUR
                                   : ceres::SPARSE_NORMAL_CHOLESKY;
  options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  options.max_num_iterations = config_.solver.max_iterations;
  options.max_solver_time_in_seconds = config_.solver.max_time_s;
  options.num_threads = config_.solver.num_threads;
  options.function_tolerance = config_.solver.function_tolerance;
  options.parameter_tolerance = config_.solver.parameter_tolerance;
  options.gradient_tolerance = config_.solver.gradient_tolerance;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);

  // summary.iterations starts with the initial state (iteration 0).
  report.iterations =
      summary.iterations.empty() ? 0 : static_cast<int32_t>(summary.iterations.size()) - 1;
  report.initial_cost = summary.initial_cost;
  report.final_cost = summary.final_cost;
  report.solve_time_s = summary.total_time_in_seconds;
  report.message = summary.message;
  switch (summary.termination_type) {
    case ceres::CONVERGENCE:
      report.termination = Termination::kConverged;
      break;
    case ceres::NO_CONVERGENCE:
      // Ceres stops for the iteration limit or the time limit; the count tells which.
      report.termination = report.iterations >= config_.solver.max_iterations
                               ? Termination::kMaxIterations
                               : Termination::kTimeCap;
      break;
    default:
      report.termination = Termination::kFailed;
      break;
  }
  return report;
}

OptimizeResult PoseGraph::Optimize() {
  OptimizeResult result;
  result.version = version_;
  if (nodes_.size() < 2) {
    result.termination = Termination::kNothingToOptimize;
    result.message = "the graph has " + std::to_string(nodes_.size()) + " node(s)";
    nodes_optimized_ = nodes_.size();  // its estimate is final: nothing left for a solve
    return result;
  }
  std::map<uint32_t, Parameters> parameters;
  for (const auto& [id, node] : nodes_) parameters.emplace(id, ToParameters(node.T_I_M));

  const bool with_registration = config_.registration.enabled && !registration_pairs_.empty();
  if (with_registration && config_.pre_optimize_new_loop_closures &&
      loop_closures_.size() > loop_closures_optimized_) {
    result.pre_optimization =
        Solve(parameters, /*registered_from=*/std::numeric_limits<uint32_t>::max(),
              config_.pre_optimization_loss_scale_sigmas);
    result.build_time_s += result.pre_optimization->build_time_s;
    result.solve_time_s += result.pre_optimization->solve_time_s;
    if (result.pre_optimization->termination == Termination::kFailed) {
      result.termination = Termination::kFailed;
      result.message = "pre-optimization: " + result.pre_optimization->message;
      return result;
    }
  }
  // Pairs with one of the newest window_submaps nodes are registered (ids increase with age).
  const size_t window = static_cast<size_t>(config_.registration.window_submaps);
  const uint32_t registered_from =
      window == 0 || nodes_.size() <= window ? 0 : std::prev(nodes_.end(), window)->first;
  SolveReport main = Solve(parameters, registered_from, config_.loop_closure_loss_scale_sigmas);
  result.termination = main.termination;
  result.iterations = main.iterations;
  result.initial_cost = main.initial_cost;
  result.final_cost = main.final_cost;
  result.build_time_s += main.build_time_s;
  result.solve_time_s += main.solve_time_s;
  result.message = main.message;
  result.edges = main.edges;
  edge_counts_ = main.edges;
  if (main.termination == Termination::kFailed) return result;

  for (auto& [id, node] : nodes_) node.T_I_M = FromParameters(parameters.at(id));
  loop_closures_optimized_ = loop_closures_.size();
  nodes_optimized_ = nodes_.size();
  result.version = ++version_;
  return result;
}

Status PoseGraph::Adopt(const PoseGraph& solved) {
  if (solved.nodes_.size() > nodes_.size() ||
      solved.loop_closures_.size() > loop_closures_.size()) {
    return Error{"pose graph: the solved copy has more nodes or loop closures than this graph"};
  }
  auto b = nodes_.cbegin();
  for (auto a = solved.nodes_.cbegin(); a != solved.nodes_.cend(); ++a, ++b) {
    if (a->first != b->first || a->second.submap != b->second.submap) {
      return Error{"pose graph: the solved copy's " + IdText(a->first) + " is not this graph's " +
                   IdText(b->first)};
    }
  }
  for (size_t i = 0; i < solved.loop_closures_.size(); ++i) {
    if (solved.loop_closures_[i].id_a != loop_closures_[i].id_a ||
        solved.loop_closures_[i].id_b != loop_closures_[i].id_b) {
      return Error{"pose graph: the solved copy's loop closure " + std::to_string(i) +
                   " is not this graph's"};
    }
  }
  for (auto it = nodes_.begin(); it != nodes_.end(); ++it) {
    const auto from = solved.nodes_.find(it->first);
    if (from != solved.nodes_.end()) {
      it->second.T_I_M = from->second.T_I_M;
    } else if (it != nodes_.begin()) {
      const Node& prev = std::prev(it)->second;
      it->second.T_I_M = prev.T_I_M * (prev.T_O_M_odometry.Inverse() * it->second.T_O_M_odometry);
    }
  }
  loop_closures_optimized_ = solved.loop_closures_optimized_;
  nodes_optimized_ = solved.nodes_optimized_;
  edge_counts_ = solved.edge_counts_;
  ++version_;
  return Status::Ok();
}

std::map<uint32_t, Pose4Dof> PoseGraph::Estimates() const {
  std::map<uint32_t, Pose4Dof> out;
  for (const auto& [id, node] : nodes_) out.emplace(id, node.T_I_M);
  return out;
}

std::map<uint32_t, Pose4Dof> PosesInOdometry(const PoseGraphState& state) {
  std::map<uint32_t, Pose4Dof> out;
  if (state.nodes.empty()) return out;
  const auto last = std::max_element(
      state.nodes.begin(), state.nodes.end(),
      [](const PoseGraphState::Node& a, const PoseGraphState::Node& b) { return a.id < b.id; });
  const Pose4Dof T_O_I = last->T_O_M_odometry * last->T_I_M.Inverse();
  for (const PoseGraphState::Node& node : state.nodes) out.emplace(node.id, T_O_I * node.T_I_M);
  // Assigned rather than computed: the composition above is exact only up to rounding.
  out[last->id] = last->T_O_M_odometry;
  return out;
}

std::map<uint32_t, Pose4Dof> PoseGraph::PosesInOdometry() const {
  return submaps::PosesInOdometry(State());
}

PoseGraphState PoseGraph::State() const {
  PoseGraphState state;
  state.version = version_;
  state.nodes.reserve(nodes_.size());
  for (const auto& [id, node] : nodes_) {
    state.nodes.push_back({.id = id, .T_O_M_odometry = node.T_O_M_odometry, .T_I_M = node.T_I_M});
  }
  state.loop_closures = loop_closures_;
  state.loop_closures_optimized = static_cast<uint32_t>(loop_closures_optimized_);
  state.nodes_optimized = static_cast<uint32_t>(nodes_optimized_);
  return state;
}

Result<PoseGraph> PoseGraph::Restore(
    const PoseGraphConfig& config, const PoseGraphState& state,
    const std::map<uint32_t, const ProcessedSubmap*>& submaps_by_id) {
  PoseGraph graph(config);
  for (size_t i = 0; i < state.nodes.size(); ++i) {
    const PoseGraphState::Node& n = state.nodes[i];
    const std::string what =
        "pose graph state: node " + std::to_string(i) + " (" + IdText(n.id) + ")";
    if (i > 0 && n.id <= state.nodes[i - 1].id) return Error{what + ": ids must increase"};
    const auto it = submaps_by_id.find(n.id);
    if (it == submaps_by_id.end() || it->second == nullptr) {
      return Error{what + ": no such submap given"};
    }
    if (it->second->id() != n.id) {
      return Error{what + ": the submap given for it has id " + std::to_string(it->second->id())};
    }
    if (!IsFinite(n.T_O_M_odometry) || !IsFinite(n.T_I_M)) {
      return Error{what + ": non-finite pose"};
    }
    // Tolerant: a persisted state may have gone through a text format.
    if (!n.T_O_M_odometry.IsApprox(it->second->submap.T_O_M, 1e-6)) {
      return Error{what + ": odometry pose differs from the submap's T_O_M"};
    }
    graph.nodes_.emplace(
        n.id, Node{.submap = it->second, .T_O_M_odometry = n.T_O_M_odometry, .T_I_M = n.T_I_M});
  }
  for (size_t i = 0; i < state.loop_closures.size(); ++i) {
    if (Status status = graph.CheckLoopClosure(state.loop_closures[i]); !status.ok()) {
      return Error{"pose graph state: loop closure " + std::to_string(i) + ": " + status.reason()};
    }
  }
  graph.loop_closures_ = state.loop_closures;
  if (state.loop_closures_optimized > state.loop_closures.size()) {
    return Error{"pose graph state: " + std::to_string(state.loop_closures_optimized) +
                 " optimized loop closures of only " + std::to_string(state.loop_closures.size())};
  }
  graph.loop_closures_optimized_ = state.loop_closures_optimized;
  if (state.nodes_optimized > state.nodes.size()) {
    return Error{"pose graph state: " + std::to_string(state.nodes_optimized) +
                 " optimized nodes of only " + std::to_string(state.nodes.size())};
  }
  graph.nodes_optimized_ = state.nodes_optimized;
  graph.version_ = state.version;
  return graph;
}

}  // namespace glocal::submaps

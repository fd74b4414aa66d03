#pragma once
// Ipopt as an OCP backend: transcribe (multiple shooting or Hermite-Simpson
// collocation), solve the sparse NLP with solve_with_ipopt, map back.
#include "backends/ipopt/ipopt_solver.hpp"
#include "backends/solver.hpp"
#include "backends/transcription/transcription.hpp"
#include "core/option_table.hpp"

namespace ocplab::backends {

/// The text options of the ipopt backend: IpoptOptions' typed fields and the
/// backend's Hessian choice.
struct IpoptOcpOptions {
  IpoptOptions ipopt;
  std::string hessian = "auto";  // auto | exact | gauss-newton | limited-memory
  double auto_switch_tol = 1e-3;
};
/// Their table (docs/backends.md); any other key is passed to Ipopt verbatim.
const core::OptionTable<IpoptOcpOptions>& ipopt_option_table();

class IpoptOcpSolver : public OcpSolver {
 public:
  /// Options (all text): tol, constr_viol_tol, acceptable_tol,
  /// acceptable_constr_viol_tol, max_iter, max_wall_time_s, linear_solver,
  /// hessian_approximation (auto [default] | exact | gauss-newton | limited-memory),
  /// auto_switch_tol (default 1e-3), warm_start, print_level,
  /// derivative_test; any other key is passed to Ipopt verbatim (a number with
  /// '.', 'e' or 'E' as a real, digits as an integer, else a string).
  explicit IpoptOcpSolver(const SolverConfig& config);

  [[nodiscard]] std::string id() const override { return "ipopt"; }
  /// Soft constraints as slack variables (transcription::SoftTranscription).
  [[nodiscard]] bool handles_soft_constraints() const override { return true; }
  [[nodiscard]] const IpoptOptions& options() const { return options_; }
  [[nodiscard]] std::string transcription() const override { return transcription_; }

 protected:
  OcpResult do_solve(const core::Ocp& ocp, const core::Trajectory& guess, const OcpResult* warm) override;

 private:
  IpoptOptions options_;
  std::string transcription_;
  transcription::HessianMode hessian_mode_ = transcription::HessianMode::exact;
  // auto: limited-memory BFGS to auto_switch_tol_, then exact Newton warm-started
  // from that point.  Exact Newton alone stalls on obstacle problems, whose
  // Lagrangian Hessian is strongly indefinite far from the optimum
  // (docs/benchmarks.md); near the optimum it converges in a few iterations.
  bool auto_ = true;  // the default
  double auto_switch_tol_ = 1e-3;
};

}  // namespace ocplab::backends

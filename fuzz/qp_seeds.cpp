// Writes the seed corpus of fuzz_qp_json: a few small QP dumps that cover the
// format's features (infinite bounds, general constraints, stage-varying
// dimensions, empty blocks).  Usage: fuzz_qp_seeds <dir>
#include <cstdio>
#include <exception>
#include <string>

#include "backends/qp/ocp_qp.hpp"
#include "backends/qp/qp_json.hpp"

namespace {

using ocplab::qp::kInf;
using ocplab::qp::OcpQp;
using ocplab::qp::OcpQpDims;

std::size_t at(int k) { return static_cast<std::size_t>(k); }

/// Deterministic, well-posed data: a discretized double integrator per state pair,
/// identity-plus weights, box bounds on the inputs.
OcpQp filled(const OcpQpDims& dims) {
  OcpQp qp(dims);
  const int n = dims.horizon();
  qp.x0.setLinSpaced(qp.x0.size(), 0.5, -0.5);
  for (int k = 0; k <= n; ++k) {
    const std::size_t s = at(k);
    if (k < n) {
      qp.A[s].setIdentity();
      if (qp.A[s].cols() > 1) qp.A[s](0, 1) = 0.1;
      qp.B[s].setConstant(0.05);
      qp.b[s].setConstant(0.01 * k);
    }
    qp.Q[s].setIdentity();
    qp.Q[s] *= 2.0;
    qp.R[s].setIdentity();
    qp.q[s].setConstant(-0.25);
    qp.r[s].setConstant(0.125);
    qp.lbu[s].setConstant(-1.0);
    qp.ubu[s].setConstant(1.0);
    qp.C[s].setConstant(1.0);
    qp.D[s].setConstant(-1.0);
    qp.lg[s].setConstant(-2.0);
    qp.ug[s].setConstant(kInf);
  }
  return qp;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_qp_seeds <dir>\n");
    return 2;
  }
  const std::string dir = argv[1];
  try {
    // The smallest QP: one interval, one state, one input.
    ocplab::qp::write_qp_json_file(filled(OcpQpDims::uniform(1, 1, 1)), dir + "/tiny.json");
    // Bounded states and a general constraint at every stage.
    OcpQp boxed = filled(OcpQpDims::uniform(3, 2, 1, 1, 1));
    for (int k = 1; k <= 3; ++k) {
      boxed.lbx[at(k)] << -5.0, -kInf;
      boxed.ubx[at(k)] << 5.0, 3.0;
    }
    ocplab::qp::write_qp_json_file(boxed, dir + "/boxed.json");
    // Stage-varying dimensions (as after a model switch) and a terminal stage without inputs.
    OcpQpDims varying;
    varying.nx = {2, 3, 3, 1};
    varying.nu = {1, 2, 1, 0};
    varying.ng = {0, 1, 0, 2};
    ocplab::qp::write_qp_json_file(filled(varying), dir + "/varying.json");
    // Unconstrained, no general constraints: every C/D/lg/ug block empty.
    ocplab::qp::write_qp_json_file(filled(OcpQpDims::uniform(2, 3, 2)), dir + "/unconstrained.json");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_qp_seeds: %s\n", e.what());
    return 1;
  }
  return 0;
}

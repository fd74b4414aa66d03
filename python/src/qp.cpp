// ocplab.QP: a stage-wise QP (the dumps of `ocplab run --dump-qp`), solved with either solver.
#include "apps/qp_output.hpp"
#include "backends/qp/qp_json.hpp"
#include "bindings.hpp"
#include "control/run_files.hpp"

namespace ocplab::python {

void bind_qp(py::module_& m) {
  py::class_<qp::OcpQp>(m, "QP", "A stage-wise QP (format ocplab-ocp-qp, backends/qp/qp_json.hpp)")
      .def_static("load", &qp::read_qp_json, py::arg("path"), "Reads a QP dump (errors name the file and field)")
      .def_static(
          "from_dict",
          [](const py::dict& d) { return qp::qp_from_json(to_json(d, "qp")); }, py::arg("qp"),
          "A QP from the dict form of to_dict()")
      .def("to_dict", [](const qp::OcpQp& q) { return to_python(qp::qp_to_json(q)); })
      .def(
          "dump", [](const qp::OcpQp& q, const std::string& path) { qp::write_qp_json_file(q, path); },
          py::arg("path"), "Writes the QP as JSON (what QP.load and `ocplab qp` read)")
      .def_property_readonly("horizon", [](const qp::OcpQp& q) { return q.dims.horizon(); })
      .def_property_readonly("nx", [](const qp::OcpQp& q) { return q.dims.nx; })
      .def_property_readonly("nu", [](const qp::OcpQp& q) { return q.dims.nu; })
      .def_property_readonly("ng", [](const qp::OcpQp& q) { return q.dims.ng; })
      .def_property_readonly("ns", [](const qp::OcpQp& q) { return q.dims.ns; })
      .def(
          "solve",
          [](const qp::OcpQp& q, const std::string& solver) {
            const apps::QpReplay r = without_gil([&] { return apps::replay_qp(q, solver, "qp", "solver"); });
            return to_python(apps::qp_solution_json(r));
          },
          py::arg("solver") = "structured",
          "Solves with 'structured' (the interior point method) or 'condensed': the dict of `ocplab qp --out` "
          "(status, iterations, objective, kkt, and x, u, pi and the multipliers per stage)");
}

}  // namespace ocplab::python

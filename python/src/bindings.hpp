#pragma once
// Shared pieces of the Python module: conversions between nlohmann::json, YAML text and
// Python objects; numpy arrays that take over C++ buffers (no copy); running work with
// the GIL released and Ctrl-C turned into KeyboardInterrupt.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/interrupt.hpp"

namespace ocplab::python {

namespace py = pybind11;

/// JSON -> dict / list / str / int / float / bool / None.
py::object to_python(const nlohmann::json& j);
/// dict / list / tuple / str / int / float / bool / None / numpy array -> JSON; anything
/// else is a TypeError naming `field`.
nlohmann::json to_json(const py::handle& value, const std::string& field);

/// A 1-D float64 numpy array that owns `values`: moved, not copied.
py::array take_vector(std::vector<double>&& values);
/// An nr x nc column-major Eigen matrix as a (nc, nr) C-order array over the same memory
/// (a trajectory stored one knot per column becomes one knot per row): moved, not copied.
py::array take_transposed(Eigen::MatrixXd&& m);

/// Installs the Ctrl-C check (core::set_interrupt_check) for the duration of one call.
class InterruptScope {
 public:
  InterruptScope();
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;

 private:
  core::InterruptCheck previous_;
};

/// Runs work() with the GIL released; a Ctrl-C during it raises KeyboardInterrupt.
template <class Work>
auto without_gil(Work&& work) -> decltype(work()) {
  InterruptScope scope;
  try {
    py::gil_scoped_release release;
    return std::forward<Work>(work)();
  } catch (const core::Interrupted&) {
    throw py::error_already_set();  // the KeyboardInterrupt PyErr_CheckSignals raised
  }
}

}  // namespace ocplab::python

namespace ocplab::problems {
struct Scenario;
}

namespace ocplab::python {

/// An ocplab.Scenario, or a shipped name or file path (loaded).
problems::Scenario scenario_of(const py::handle& scenario);

/// A progress argument: False/None (nothing), True (a line per iteration or tick on
/// stdout, like the CLI on a terminal), or a callable called with a dict.
struct Progress {
  bool print = false;
  py::object callback;  // None or callable
  explicit Progress(const py::object& arg);
  [[nodiscard]] bool active() const { return print || !callback.is_none(); }
  /// Calls the callback with `record` (takes the GIL) or prints `line`.
  void operator()(const nlohmann::json& record, const std::string& line) const;
};

void bind_errors(py::module_& m);
void bind_scenario(py::module_& m);
void bind_solve(py::module_& m);
void bind_loop(py::module_& m);
void bind_qp(py::module_& m);

}  // namespace ocplab::python

// `import ocplab` (python/ocplab/__init__.py re-exports this extension, ocplab._ocplab).
#include "bindings.hpp"

PYBIND11_MODULE(_ocplab, m) {
  m.doc() = "ocplab: optimal control and NMPC of free-flying robots (C++ core; docs/python.md)";
  m.attr("__version__") = OCPLAB_VERSION;
  ocplab::python::bind_errors(m);
  ocplab::python::bind_scenario(m);
  ocplab::python::bind_solve(m);
  ocplab::python::bind_loop(m);
  ocplab::python::bind_qp(m);
}

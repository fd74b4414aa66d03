# Solver backends behind the one solver interface (DESIGN.md "Solver interface").
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)

# The stage-wise QP layer: data, KKT check, structured and condensed solvers, JSON dump.
add_library(ocplab_qp STATIC
  qp/ocp_qp.cpp
  qp/riccati.cpp
  qp/structured_ipm.cpp
  qp/active_set_riccati.cpp
  qp/condensed_qp.cpp
  qp/qp_json.cpp
)
target_link_libraries(ocplab_qp PUBLIC ocplab_core nlohmann_json::nlohmann_json PRIVATE ocplab_warnings)

set(OCPLAB_BACKENDS_SOURCES
  nlp_summary.cpp
  ipopt/ipopt_solver.cpp
  ipopt/ipopt_options.cpp
  ipopt/ipopt_tnlp.cpp
  solver.cpp
  ipopt/ipopt_ocp_solver.cpp
  transcription/transcription.cpp
  transcription/stage_terms.cpp
  transcription/multiple_shooting.cpp
  transcription/collocation.cpp
  transcription/single_shooting.cpp
  transcription/soft_transcription.cpp
  rti/rti_sqp.cpp
  rti/rti_ocp_solver.cpp
  altro/altro_problem.cpp
  altro/stage_functions.cpp
  altro/altro_workspace.cpp
  altro/altro_solver.cpp
  altro/projection.cpp
  altro/altro_ocp_solver.cpp
  nlopt/slsqp.cpp
  nlopt/slsqp_ocp_solver.cpp
)

add_library(ocplab_backends STATIC ${OCPLAB_BACKENDS_SOURCES})
target_link_libraries(ocplab_backends
  PUBLIC ocplab_core ocplab_integrators ocplab_qp
  PRIVATE PkgConfig::IPOPT ocplab_warnings)
# Ipopt's headers are third-party: SYSTEM, so our warning flags do not apply to them.
target_include_directories(ocplab_backends SYSTEM PRIVATE ${IPOPT_INCLUDE_DIRS})

# ALTRO's projection: SuiteSparse CHOLMOD (Debian libsuitesparse-dev).
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
target_include_directories(ocplab_backends SYSTEM PRIVATE ${CHOLMOD_INCLUDE_DIR})
target_link_libraries(ocplab_backends PRIVATE ${CHOLMOD_LIBRARY})

# NLopt: SLSQP as an OCP backend, and derivative-free minimization for closed-loop tuning.
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt)
target_link_libraries(ocplab_backends PRIVATE PkgConfig::NLOPT)
add_library(ocplab_nlopt STATIC nlopt/derivative_free.cpp)
target_link_libraries(ocplab_nlopt PUBLIC ocplab_core PRIVATE PkgConfig::NLOPT ocplab_warnings)

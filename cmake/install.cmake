# `cmake --install <build> [--prefix P]`: the libraries, their headers, the `ocplab` tool,
# the data files (shipped scenarios, report scripts) and the exported CMake package:
#
#   find_package(ocplab 0.1 REQUIRED)
#   target_link_libraries(app PRIVATE ocplab::control)   # or ocplab::core, ocplab::backends, ...
#
# Layout under the prefix:
#   bin/ocplab
#   lib/libocplab_<part>.a                 (static; position independent)
#   include/ocplab/<folder>/*.hpp          (#include "core/ocp.hpp" as in the tree)
#   lib/cmake/ocplab/                      (ocplabConfig.cmake, targets, version)
#   share/ocplab/problems/.../scenarios/   (problems::data_directory())
#   share/ocplab/reports/                  (ocplab report)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# The exported targets, by their names in the ocplab:: namespace.  ocplab_sundials and
# ocplab_warnings are link-only dependencies of the static libraries (SUNDIALS's
# libraries; the sanitizer link flags of a sanitized build) and come along.
set(OCPLAB_EXPORTED_LIBRARIES core integrators problems qp backends nlopt sim control apps sundials warnings)
foreach(part ${OCPLAB_EXPORTED_LIBRARIES})
  set_target_properties(ocplab_${part} PROPERTIES EXPORT_NAME ${part})
  list(APPEND OCPLAB_EXPORTED_TARGETS ocplab_${part})
endforeach()

set(OCPLAB_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/ocplab)
install(TARGETS ${OCPLAB_EXPORTED_TARGETS} ocplab
  EXPORT ocplabTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY core integrators problems backends sim control apps
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ocplab
  FILES_MATCHING PATTERN "*.hpp")
install(EXPORT ocplabTargets NAMESPACE ocplab:: DESTINATION ${OCPLAB_INSTALL_CMAKEDIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/ocplabConfig.cmake.in
  ${PROJECT_BINARY_DIR}/ocplabConfig.cmake INSTALL_DESTINATION ${OCPLAB_INSTALL_CMAKEDIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/ocplabConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/ocplabConfig.cmake ${PROJECT_BINARY_DIR}/ocplabConfigVersion.cmake
  DESTINATION ${OCPLAB_INSTALL_CMAKEDIR})

# Data files at the paths problems::data_directory() expects.
install(DIRECTORY problems/freeflyer/scenarios
  DESTINATION ${CMAKE_INSTALL_DATADIR}/ocplab/problems/freeflyer FILES_MATCHING PATTERN "*.yaml")
install(DIRECTORY problems/models/scenarios
  DESTINATION ${CMAKE_INSTALL_DATADIR}/ocplab/problems/models FILES_MATCHING PATTERN "*.yaml")
install(DIRECTORY reports/ DESTINATION ${CMAKE_INSTALL_DATADIR}/ocplab/reports FILES_MATCHING PATTERN "*.py")

# The Python module `ocplab` (docs/python.md): pybind11 over the same static libraries as
# the CLI, built into <build>/python/ocplab (PYTHONPATH=<build>/python) and installed
# under OCPLAB_PYTHON_INSTALL_DIR.  Needs Debian's pybind11-dev and, at run time, numpy.
pybind11_add_module(ocplab_python MODULE NO_EXTRAS
  src/module.cpp
  src/convert.cpp
  src/scenario.cpp
  src/solve.cpp
  src/loop.cpp
  src/qp.cpp
)
set_target_properties(ocplab_python PROPERTIES
  OUTPUT_NAME _ocplab
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/ocplab
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
target_link_libraries(ocplab_python PRIVATE ocplab_apps ocplab_warnings)
target_compile_definitions(ocplab_python PRIVATE OCPLAB_VERSION="${PROJECT_VERSION}")

# The pure-Python part of the package, next to the extension.
set(OCPLAB_PYTHON_FILES ocplab/__init__.py)
foreach(f ${OCPLAB_PYTHON_FILES})
  add_custom_command(TARGET ocplab_python POST_BUILD
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/${f} ${CMAKE_BINARY_DIR}/python/${f})
endforeach()

install(TARGETS ocplab_python LIBRARY DESTINATION ${OCPLAB_PYTHON_INSTALL_DIR}/ocplab)
install(FILES ${OCPLAB_PYTHON_FILES} DESTINATION ${OCPLAB_PYTHON_INSTALL_DIR}/ocplab)

# The Python module, when pybind11 is there.  The interpreter is Debian's /usr/bin/python3
# when it exists (numpy and matplotlib come as Debian packages there), else the first
# python3 found; -DPython_EXECUTABLE=... chooses another (same major.minor at run time).
set(OCPLAB_HAVE_PYTHON OFF)
if(OCPLAB_BUILD_PYTHON AND OCPLAB_SANITIZE)
  # An ASan-instrumented extension cannot be loaded by an uninstrumented interpreter; the
  # sanitizer build checks the same C++ through the GoogleTest suite.
  message(STATUS "ocplab: no Python module in a sanitizer build")
elseif(OCPLAB_BUILD_PYTHON)
  if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python of the ocplab module")
  endif()
  set(PYBIND11_FINDPYTHON ON)
  find_package(Python COMPONENTS Interpreter Development.Module QUIET)
  if(Python_FOUND)
    find_package(pybind11 2.6 CONFIG QUIET)
  endif()
  if(Python_FOUND AND pybind11_FOUND)
    set(OCPLAB_HAVE_PYTHON ON)
    # Where `cmake --install` puts the package, relative to the prefix: Debian's interpreters
    # read lib/python3.X/dist-packages (so the default prefix /usr/local is on their path),
    # others lib/python3.X/site-packages.  Another prefix needs PYTHONPATH.
    execute_process(COMMAND ${Python_EXECUTABLE} -c "import sys; print(any(p.endswith('dist-packages') for p in sys.path))"
      OUTPUT_VARIABLE OCPLAB_PYTHON_DEBIAN OUTPUT_STRIP_TRAILING_WHITESPACE)
    set(OCPLAB_PYTHON_DEFAULT_DIR lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages)
    if(OCPLAB_PYTHON_DEBIAN STREQUAL "True")
      set(OCPLAB_PYTHON_DEFAULT_DIR lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages)
    endif()
    set(OCPLAB_PYTHON_INSTALL_DIR ${OCPLAB_PYTHON_DEFAULT_DIR} CACHE STRING
        "Install folder of the Python package, relative to the prefix (or absolute)")
    add_subdirectory(python)
    message(STATUS "ocplab: Python module for ${Python_EXECUTABLE} (${Python_VERSION}), installs to ${OCPLAB_PYTHON_INSTALL_DIR}")
  else()
    message(STATUS "ocplab: no Python module (needs pybind11-dev and python3-dev)")
  endif()
endif()

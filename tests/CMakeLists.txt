include(GoogleTest)

# Replaces the global operator new to count allocations (tests/support/allocation_counter.hpp).
add_library(ocplab_test_allocations OBJECT support/allocation_counter.cpp)
target_link_libraries(ocplab_test_allocations PRIVATE ocplab_warnings)
target_include_directories(ocplab_test_allocations PRIVATE ${PROJECT_SOURCE_DIR})
if(OCPLAB_SANITIZE)
  target_compile_definitions(ocplab_test_allocations PRIVATE OCPLAB_SANITIZE)
endif()

# ocplab_add_test(<name> SOURCES <files...> LIBS <targets...>)
# One test executable per module folder; each test file mirrors one module.
function(ocplab_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} ocplab_test_allocations GTest::gtest GTest::gtest_main ocplab_warnings)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

add_subdirectory(core)
add_subdirectory(integrators)
add_subdirectory(problems)
add_subdirectory(backends)
add_subdirectory(sim)
add_subdirectory(control)
add_subdirectory(apps)
add_subdirectory(reports)

# The include layering of docs/design.md (core <- integrators <- problems <- backends <- control <- apps;
# sim beside control, below it), core/ naming no model's state group (problems/freeflyer/ names p, v, q, w),
# and the checkers' own self-test.
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME Layering.IncludesRunDownTheHouse COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/layering.py ${PROJECT_SOURCE_DIR})
add_test(NAME Layering.CheckerCatchesAnUpwardInclude COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/layering.py --self-test)
add_test(NAME Layering.CoreNamesNoModelStateGroup COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/layering.py --core-group-names ${PROJECT_SOURCE_DIR})

# The installed package (cmake --install): a C++ project outside the tree builds against
# find_package(ocplab) and plans with it; the installed tool and Python module run on the
# installed data files (tests/install/test_install.sh).  Not in sanitizer builds (the
# same code runs there through every other test; the consumer's build would double).
if(NOT OCPLAB_SANITIZE)
  add_test(NAME Install.ConsumerBuildsAgainstThePackage
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/test_install.sh ${CMAKE_BINARY_DIR}
                   $<$<BOOL:${OCPLAB_HAVE_PYTHON}>:${Python_EXECUTABLE}>)
  set_tests_properties(Install.ConsumerBuildsAgainstThePackage PROPERTIES TIMEOUT 600)
endif()

# The Python module's pytest suite (tests/python), one ctest entry per file, and the
# examples of examples/python in their quick mode.
if(OCPLAB_HAVE_PYTHON)
  file(GLOB OCPLAB_PYTHON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
  foreach(file ${OCPLAB_PYTHON_TESTS})
    get_filename_component(stem ${file} NAME_WE)
    add_test(NAME Python.${stem} COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${file}
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(Python.${stem} PROPERTIES TIMEOUT 600
      ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;OCPLAB_SOURCE_DIR=${PROJECT_SOURCE_DIR};MPLBACKEND=Agg")
  endforeach()
  file(GLOB OCPLAB_PYTHON_EXAMPLES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/python/*.py)
  foreach(file ${OCPLAB_PYTHON_EXAMPLES})
    get_filename_component(stem ${file} NAME_WE)
    add_test(NAME PythonExample.${stem} COMMAND ${Python_EXECUTABLE} ${file} --quick --out ${CMAKE_CURRENT_BINARY_DIR}/examples/${stem}
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(PythonExample.${stem} PROPERTIES TIMEOUT 600
      ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;MPLBACKEND=Agg")
  endforeach()
endif()

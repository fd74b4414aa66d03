# The report code's computations (Python, no matplotlib needed), run by ctest with
# Debian's interpreter when it is there.
find_program(OCPLAB_TEST_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT OCPLAB_TEST_PYTHON)
  find_program(OCPLAB_TEST_PYTHON NAMES python3)
endif()
if(OCPLAB_TEST_PYTHON)
  add_test(NAME reports.PerformanceProfile
           COMMAND ${OCPLAB_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_profiles.py)
  add_test(NAME reports.MarkersReplaceTheGeneratedText
           COMMAND ${OCPLAB_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_markers.py)
else()
  message(WARNING "ocplab: no python3, tests/reports/test_profiles.py and test_markers.py are not registered")
endif()

# Every dependency comes from a Debian package (scripts/install_deps.sh installs them).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)

# SUNDIALS: Debian's CMake package config also lists static Fortran targets that
# are not always installed, so the C libraries are located directly.
find_path(SUNDIALS_INCLUDE_DIR cvode/cvode.h REQUIRED)
foreach(lib cvode nvecserial sunmatrixdense sunlinsoldense)
  find_library(SUNDIALS_${lib}_LIBRARY NAMES sundials_${lib} REQUIRED)
  list(APPEND SUNDIALS_LIBRARIES ${SUNDIALS_${lib}_LIBRARY})
endforeach()
add_library(ocplab_sundials INTERFACE)
target_include_directories(ocplab_sundials SYSTEM INTERFACE ${SUNDIALS_INCLUDE_DIR})
target_link_libraries(ocplab_sundials INTERFACE ${SUNDIALS_LIBRARIES})

if(OCPLAB_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(OCPLAB_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

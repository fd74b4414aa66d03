cmake_minimum_required(VERSION 3.25)
project(ocplab VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Every library is position independent: the Python module (python/) links the same static
# libraries into a shared object.  -fno-semantic-interposition keeps GCC inlining and
# specialising functions with external linkage as without -fPIC; the executables' links
# turn the remaining PLT and GOT references into direct ones.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-fno-semantic-interposition)

option(OCPLAB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(OCPLAB_BUILD_TESTS "Build the GoogleTest suite" ON)
option(OCPLAB_BUILD_BENCHMARKS "Build the Google Benchmark binaries" ON)
# The Python module (python/, docs/python.md): on when pybind11 is found (Debian pybind11-dev).
option(OCPLAB_BUILD_PYTHON "Build the Python module when pybind11 is found" ON)
# The libFuzzer targets in fuzz/ (clang only; scripts/fuzz.sh).  A fuzz build
# configures only the libraries they link (core, integrators, problems, the QP
# layer), instrumented with libFuzzer's coverage, ASan and UBSan.
option(OCPLAB_FUZZ "Build only the libFuzzer targets (needs clang)" OFF)
if(OCPLAB_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "OCPLAB_FUZZ needs clang (libFuzzer): CXX=clang++ cmake -DOCPLAB_FUZZ=ON ...")
  endif()
  set(OCPLAB_BUILD_TESTS OFF CACHE BOOL "" FORCE)
  set(OCPLAB_BUILD_BENCHMARKS OFF CACHE BOOL "" FORCE)
endif()

# Target instruction set of every translation unit (Eigen's packets must be the same
# everywhere): auto = x86-64-v3 (AVX2, FMA) when the building machine has it, else the
# compiler's default; native; none; or any -march value (x86-64-v2, ...).  The small
# dense blocks of the QP layer and the sensitivities run about 2x faster with AVX2 and
# FMA than with the SSE2 default (docs/benchmarks.md).  A binary built with auto or
# native runs only on machines with the same extensions: packages for others set
# OCPLAB_ARCH=none or a lower level.
set(OCPLAB_ARCH "auto" CACHE STRING "Instruction set: auto, native, none, or a -march value")
if(OCPLAB_ARCH STREQUAL "auto")
  include(CheckCXXSourceRuns)
  set(CMAKE_REQUIRED_FLAGS "-march=x86-64-v3")
  check_cxx_source_runs("int main() { return __builtin_cpu_supports(\"avx2\") && __builtin_cpu_supports(\"fma\") ? 0 : 1; }"
                        OCPLAB_HOST_HAS_X86_64_V3)
  unset(CMAKE_REQUIRED_FLAGS)
  set(OCPLAB_MARCH "")
  if(OCPLAB_HOST_HAS_X86_64_V3)
    set(OCPLAB_MARCH "x86-64-v3")
  endif()
elseif(OCPLAB_ARCH STREQUAL "none")
  set(OCPLAB_MARCH "")
else()
  set(OCPLAB_MARCH "${OCPLAB_ARCH}")
endif()
if(OCPLAB_MARCH)
  add_compile_options(-march=${OCPLAB_MARCH})
endif()
message(STATUS "ocplab: instruction set -march=${OCPLAB_MARCH} (OCPLAB_ARCH=${OCPLAB_ARCH})")

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

include(cmake/dependencies.cmake)

# Warning flags for our own targets only (third-party headers are SYSTEM includes).
add_library(ocplab_warnings INTERFACE)
target_compile_options(ocplab_warnings INTERFACE -Wall -Wextra -Wpedantic -Werror)
# GCC 12's -Wrestrict misfires inside libstdc++'s std::string concatenation at -O2
# (GCC bug 105329); it reports no problem of ours.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(ocplab_warnings INTERFACE -Wno-restrict)
endif()
if(OCPLAB_SANITIZE)
  target_compile_options(ocplab_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(ocplab_warnings INTERFACE -fsanitize=address,undefined)
endif()

if(OCPLAB_FUZZ)
  target_compile_options(ocplab_warnings INTERFACE -fsanitize=fuzzer-no-link,address,undefined
                                                   -fno-omit-frame-pointer -fno-sanitize-recover=all
                                                   -fsanitize-coverage-ignorelist=${PROJECT_SOURCE_DIR}/fuzz/coverage_ignorelist.txt)
  target_link_options(ocplab_warnings INTERFACE -fsanitize=address,undefined)
endif()

add_subdirectory(core)
add_subdirectory(integrators)
add_subdirectory(problems)
add_subdirectory(backends)
if(OCPLAB_FUZZ)
  add_subdirectory(fuzz)
  return()
endif()
add_subdirectory(sim)
add_subdirectory(control)
add_subdirectory(apps)
add_subdirectory(reports)
include(cmake/python.cmake)
include(cmake/install.cmake)

if(OCPLAB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(OCPLAB_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

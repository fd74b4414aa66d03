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

option(OCPLAB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(OCPLAB_BUILD_TESTS "Build the GoogleTest suite" ON)
option(OCPLAB_BUILD_BENCHMARKS "Build the Google Benchmark binaries" ON)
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

if(OCPLAB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(OCPLAB_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

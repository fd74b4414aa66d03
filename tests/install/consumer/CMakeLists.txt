# A project outside ocplab's tree that uses the installed package (tests/install/test_install.sh).
cmake_minimum_required(VERSION 3.25)
project(ocplab_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(ocplab 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE ocplab::control)

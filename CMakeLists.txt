cmake_minimum_required(VERSION 3.25)
# C is enabled because PCL's VTK targets reference MPI::MPI_C, which needs the C language.
project(symscan VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
# -O2 with asserts off for RelWithDebInfo; never -march=native (PCL is built without AVX).
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g1 -DNDEBUG")

option(SYMSCAN_BUILD_TESTS "Build unit and integration tests" ON)
option(SYMSCAN_BUILD_BENCH "Build the benchmark command (links PCL)" ON)
option(SYMSCAN_FUZZ "Build only the libFuzzer targets (requires clang)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
add_compile_options(-Wall -Wextra)
include_directories(${CMAKE_CURRENT_SOURCE_DIR})

include(eigen)

if(SYMSCAN_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()

include(tbb)
include(openmp)
include(nanoflann)
include(spdlog)
include(nlohmann_json)
include(openvdb)
include(grpc)
include(cli11)

add_subdirectory(proto)
add_subdirectory(engine)
add_subdirectory(server)
add_subdirectory(client)

if(SYMSCAN_BUILD_TESTS)
  include(gtest)
  enable_testing()
  add_subdirectory(tests)
endif()

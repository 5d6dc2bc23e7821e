cmake_minimum_required(VERSION 3.25)
project(shearcell VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
# ISO C++ without GNU extensions. Contraction is not switched off by it (g++ 12 fuses a*b+c into an
# FMA at -O3 -march=native): the engine's bits are those of the host ISA, and only the exact predicates,
# below, are compiled with -ffp-contract=off.
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SHEARCELL_PORTABLE "Build for baseline x86-64 (SSE2) instead of the host's SIMD level" OFF)
option(SHEARCELL_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SHEARCELL_BUILD_BENCH "Build the Google Benchmark suite" ON)
option(SHEARCELL_WITH_CGAL "Build the CGAL reference tests and benchmarks" ON)
option(SHEARCELL_FUZZ "Build the libFuzzer target (clang only)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)

# Host SIMD detection, as GROMACS does: the default build targets this machine; the portable build
# targets baseline x86-64 so one binary runs anywhere.
if(SHEARCELL_PORTABLE)
  set(SHEARCELL_ARCH_FLAGS "")
  set(SHEARCELL_SIMD_LEVEL "portable (SSE2)")
else()
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag("-march=native" SHEARCELL_HAS_MARCH_NATIVE)
  if(SHEARCELL_HAS_MARCH_NATIVE)
    set(SHEARCELL_ARCH_FLAGS "-march=native")
    set(SHEARCELL_SIMD_LEVEL "native")
  endif()
endif()

add_compile_options(-Wall -Wextra -Wpedantic ${SHEARCELL_ARCH_FLAGS})

# kernels/: pure data-parallel functions (header-only apart from the exact predicates).
# src/<module>/: one static library per module, so a module's tests build only what they use.
# The command line lives in src/cli and is linked only into the executable.
file(GLOB_RECURSE SHEARCELL_KERNEL_SOURCES CONFIGURE_DEPENDS kernels/*.cpp)
# Error-free transformations in the exact predicates break under FMA contraction or fast-math.
set_source_files_properties(${SHEARCELL_KERNEL_SOURCES} PROPERTIES
  COMPILE_OPTIONS "-ffp-contract=off;-fno-fast-math")
add_library(shearcell_kernels STATIC ${SHEARCELL_KERNEL_SOURCES} kernels/lees_edwards.h)
set_target_properties(shearcell_kernels PROPERTIES LINKER_LANGUAGE CXX)
target_include_directories(shearcell_kernels PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(shearcell_kernels PUBLIC OpenMP::OpenMP_CXX)
target_compile_definitions(shearcell_kernels PUBLIC
  SHEARCELL_VERSION="${PROJECT_VERSION}" SHEARCELL_SIMD_LEVEL="${SHEARCELL_SIMD_LEVEL}")

function(shearcell_module name dir)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${dir}/*.cpp)
  add_library(${name} STATIC ${sources} src/core/errors.h)
  set_target_properties(${name} PROPERTIES LINKER_LANGUAGE CXX)
  target_link_libraries(${name} PUBLIC shearcell_kernels ${ARGN})
endfunction()

shearcell_module(shearcell_io src/io ${HDF5_C_LIBRARIES})
target_include_directories(shearcell_io SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
target_compile_definitions(shearcell_io PUBLIC ${HDF5_DEFINITIONS})
# Private: only summary_json.cpp includes it, so the other modules compile without it.
target_link_libraries(shearcell_io PRIVATE nlohmann_json::nlohmann_json)
shearcell_module(shearcell_config src/config PkgConfig::TOMLPP)
shearcell_module(shearcell_analysis src/analysis)
shearcell_module(shearcell_engine src/engine shearcell_io shearcell_config shearcell_analysis)
file(GLOB_RECURSE SHEARCELL_CORE_SOURCES CONFIGURE_DEPENDS src/core/*.cpp)
target_sources(shearcell_engine PRIVATE ${SHEARCELL_CORE_SOURCES})

add_library(shearcell_core INTERFACE)
target_link_libraries(shearcell_core INTERFACE shearcell_engine)
target_include_directories(shearcell_core INTERFACE ${CLI11_INCLUDE_DIR})

file(GLOB SHEARCELL_CLI_SOURCES CONFIGURE_DEPENDS src/cli/*.cpp)
add_executable(shearcell ${SHEARCELL_CLI_SOURCES})
target_link_libraries(shearcell PRIVATE shearcell_core)

if(SHEARCELL_WITH_CGAL)
  find_package(CGAL QUIET)
  if(NOT CGAL_FOUND)
    message(STATUS "CGAL not found: the CGAL reference tests and benchmarks are skipped")
    set(SHEARCELL_WITH_CGAL OFF)
  endif()
endif()

# The Python package's extension module (python/), optional: skipped without pybind11.
option(SHEARCELL_BUILD_PYTHON "Build the Python module shearcell._core (needs pybind11)" ON)
if(SHEARCELL_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(SHEARCELL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SHEARCELL_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()
if(SHEARCELL_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

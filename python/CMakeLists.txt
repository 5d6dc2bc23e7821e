# shearcell._core: the analyses of src/analysis for Python (pybind11), built beside the engine when
# pybind11 is installed (Debian pybind11-dev, python3-pybind11). The module is compiled from the
# same sources as the engine's shearcell_analysis library, position-independent, so the engine's own
# libraries stay as they are. It is written to <build>/python/shearcell/, which the package in
# python/shearcell/ finds by itself (python/shearcell/_extension.py).
find_program(SHEARCELL_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(SHEARCELL_PYTHON)
  set(Python_EXECUTABLE ${SHEARCELL_PYTHON})
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "pybind11 not found: the Python module shearcell._core is skipped "
                 "(apt-get install pybind11-dev python3-pybind11)")
  return()
endif()

file(GLOB SHEARCELL_ANALYSIS_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/analysis/*.cpp)
set(SHEARCELL_PREDICATE_SOURCES ${PROJECT_SOURCE_DIR}/kernels/predicates.cpp)
# As for the engine: the exact predicates' error-free transformations need these.
set_source_files_properties(${SHEARCELL_PREDICATE_SOURCES} PROPERTIES
  COMPILE_OPTIONS "-ffp-contract=off;-fno-fast-math")
pybind11_add_module(shearcell_python_core MODULE NO_EXTRAS bindings/core_module.cpp
                    ${SHEARCELL_ANALYSIS_SOURCES} ${SHEARCELL_PREDICATE_SOURCES})
target_include_directories(shearcell_python_core PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(shearcell_python_core PRIVATE OpenMP::OpenMP_CXX)
set_target_properties(shearcell_python_core PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/shearcell)
set(SHEARCELL_PYTHON_MODULE_DIR ${PROJECT_BINARY_DIR}/python PARENT_SCOPE)

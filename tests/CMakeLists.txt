find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per test file, so a failing file names itself; tests/slow/ holds the long physics
# validations (ctest label `slow`, skipped by the default `ctest -LE slow`).
file(GLOB SHEARCELL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
file(GLOB SHEARCELL_SLOW_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/slow/*.cpp)
file(GLOB SHEARCELL_CGAL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cgal/*.cpp)

function(shearcell_add_test source label)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  # A module's tests link only that module, so they build while other modules are mid-change.
  if(name MATCHES "^test_(delaunay|predicates|vortices|vortex_tracks|msd|near_pairs|pair_correlation|analysis)")
    set(lib shearcell_analysis)
  elseif(name MATCHES "^test_config")
    set(lib shearcell_config)
  elseif(name MATCHES "^test_(hdf5|h5md|checkpoint_file|json)")
    set(lib shearcell_io)
  else()
    set(lib shearcell_core)
  endif()
  target_link_libraries(${name} PRIVATE ${lib} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    SHEARCELL_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
    SHEARCELL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SHEARCELL_BINARY="$<TARGET_FILE:shearcell>")
  if(lib STREQUAL "shearcell_core")
    add_dependencies(${name} shearcell)  # end-to-end tests drive the executable
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${label})
  set(SHEARCELL_LAST_TEST ${name} PARENT_SCOPE)
endfunction()

foreach(source ${SHEARCELL_TEST_SOURCES})
  shearcell_add_test(${source} default)
endforeach()
foreach(source ${SHEARCELL_SLOW_TEST_SOURCES})
  shearcell_add_test(${source} slow)
endforeach()
if(SHEARCELL_WITH_CGAL)
  foreach(source ${SHEARCELL_CGAL_TEST_SOURCES})
    shearcell_add_test(${source} default)
    target_link_libraries(${SHEARCELL_LAST_TEST} PRIVATE CGAL::CGAL)
  endforeach()
endif()

# The sweep workflow (Python, Snakemake): tests/workflow, run by pytest against the built engine.
find_program(SHEARCELL_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(SHEARCELL_PYTHON)
  add_test(NAME workflow.pytest
           COMMAND ${SHEARCELL_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/workflow
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(workflow.pytest PROPERTIES LABELS default TIMEOUT 900
                       ENVIRONMENT "SHEARCELL=$<TARGET_FILE:shearcell>")
  # `shearcell export --format h5md3d` read by MDAnalysis (skips when it is not installed).
  add_test(NAME export.mdanalysis
           COMMAND ${SHEARCELL_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/export
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(export.mdanalysis PROPERTIES LABELS default TIMEOUT 300
                       SKIP_REGULAR_EXPRESSION "[0-9]+ skipped"
                       ENVIRONMENT "SHEARCELL=$<TARGET_FILE:shearcell>")
endif()

# The Python package (python/): load() and the bindings shearcell._core against the engine, by
# pytest against the built engine and module (the binding tests skip when pybind11 was not found).
if(SHEARCELL_PYTHON)
  add_test(NAME python.pytest
           COMMAND ${SHEARCELL_PYTHON} -m pytest -q -rs -p no:cacheprovider ${PROJECT_SOURCE_DIR}/python/tests
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set(SHEARCELL_PYTHONPATH ${PROJECT_SOURCE_DIR}/python)
  if(SHEARCELL_PYTHON_MODULE_DIR)
    string(APPEND SHEARCELL_PYTHONPATH ":${SHEARCELL_PYTHON_MODULE_DIR}")
  endif()
  set_tests_properties(python.pytest PROPERTIES LABELS default TIMEOUT 600
                       ENVIRONMENT "SHEARCELL=$<TARGET_FILE:shearcell>;PYTHONPATH=${SHEARCELL_PYTHONPATH}")
endif()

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
  if(name MATCHES "^test_(delaunay|predicates|vortices|vortex_tracks|msd|pair_correlation|analysis)")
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
endif()

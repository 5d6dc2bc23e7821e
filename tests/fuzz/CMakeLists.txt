# libFuzzer target for the scene config. Configure with `cmake --preset fuzz` (clang++,
# SHEARCELL_FUZZ=ON), build target fuzz_config, run e.g.
#   build/fuzz/tests/fuzz/fuzz_config -max_total_time=60 build/fuzz/corpus tests/fuzz/corpus
# (the first directory collects what the fuzzer finds; the seed corpus stays as committed).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SHEARCELL_FUZZ needs clang++ (libFuzzer): configure with `cmake --preset fuzz`")
endif()

set(SHEARCELL_FUZZ_SANITIZERS address,undefined)
set(SHEARCELL_FUZZ_COMMON_FLAGS -fno-sanitize-recover=undefined -fno-omit-frame-pointer)

# The library under test gets the coverage instrumentation and the sanitizers too, or libFuzzer
# would steer blind through it; `fuzzer-no-link` leaves libFuzzer's main out of the library.
target_compile_options(shearcell_config PRIVATE
  -fsanitize=fuzzer-no-link,${SHEARCELL_FUZZ_SANITIZERS} ${SHEARCELL_FUZZ_COMMON_FLAGS})
# Whatever else links the instrumented library in this tree (the shearcell executable) then needs
# the sanitizer runtimes, which also provide the coverage callbacks.
target_link_options(shearcell_config INTERFACE -fsanitize=${SHEARCELL_FUZZ_SANITIZERS})

# Debian's toml++ is a prebuilt shared library, invisible to the instrumentation. In this build
# tree only, compile it header-only so its parser is instrumented and checked as well.
get_target_property(SHEARCELL_TOMLPP_OPTIONS PkgConfig::TOMLPP INTERFACE_COMPILE_OPTIONS)
if(SHEARCELL_TOMLPP_OPTIONS)
  list(TRANSFORM SHEARCELL_TOMLPP_OPTIONS REPLACE "^-DTOML_HEADER_ONLY=0$" "-DTOML_HEADER_ONLY=1")
  list(REMOVE_ITEM SHEARCELL_TOMLPP_OPTIONS "-DTOML_SHARED_LIB=1")
  set_target_properties(PkgConfig::TOMLPP PROPERTIES
    INTERFACE_COMPILE_OPTIONS "${SHEARCELL_TOMLPP_OPTIONS}")
endif()

add_executable(fuzz_config fuzz_config.cpp)
target_link_libraries(fuzz_config PRIVATE shearcell_config)
target_compile_options(fuzz_config PRIVATE
  -fsanitize=fuzzer,${SHEARCELL_FUZZ_SANITIZERS} ${SHEARCELL_FUZZ_COMMON_FLAGS})
target_link_options(fuzz_config PRIVATE -fsanitize=fuzzer,${SHEARCELL_FUZZ_SANITIZERS})

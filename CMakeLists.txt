cmake_minimum_required(VERSION 3.25)
project(horde VERSION 0.1.0 LANGUAGES CXX)

# horde: many general value functions ("demons") learned off-policy, in real time,
# from one robot's sensorimotor stream. See README.md and docs/architecture.md.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HORDE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HORDE_BUILD_TESTS "Build the GoogleTest suite" ON)
option(HORDE_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(HORDE_BUILD_PYTHON "Build the Python module horde (pybind11)" ON)

# Warnings are errors in project code only (dependencies are included as SYSTEM).
set(HORDE_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
    -Wold-style-cast -Wcast-align -Woverloaded-virtual -Wnull-dereference -Werror
    # g++ 12 warns on designated initializers that leave defaulted members out,
    # which is how Transition{.x_t = x, ...} is meant to be written.
    -Wno-missing-field-initializers)
if(HORDE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  # Not position-independent: at -O0, UBSan's check descriptors give a test
  # binary tens of MB of data and millions of dynamic relocations, which a PIE
  # resolves at every start (0.5 s for `horde --help`; the CLI tests start
  # thousands of processes). -no-pie resolves them at link time: 0.3 s.
  add_link_options(-fsanitize=address,undefined -no-pie)
endif()

find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(muparser REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)
find_package(mujoco REQUIRED)

# ---- the layers --------------------------------------------------------------
# One static library per concept folder, each linking only the layers below it
# (docs/architecture.md), from the bottom:
#
#   util, state -> features, traces -> learners -> questions -> engine
#     -> robots, streams, report -> run -> experiments, bench -> cli, python
#
# Dependencies are PRIVATE: a layer cannot reach a higher one through a lower
# one, and a layer that calls upward fails to link (tests/layering/ proves
# it). scripts/check-layers.py checks every #include against the same order.
#
# horde_layer(NAME [DEPS layer...] [LIBS external...]): the library of
# src/NAME/ (every .cc below it).
function(horde_layer name)
  cmake_parse_arguments(L "" "" "DEPS;LIBS" ${ARGN})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${name}/*.cc)
  add_library(horde_${name} STATIC ${sources})
  target_include_directories(horde_${name} PUBLIC ${PROJECT_SOURCE_DIR}/include
                                           PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_options(horde_${name} PRIVATE ${HORDE_WARNINGS})
  set(deps)
  foreach(d IN LISTS L_DEPS)
    list(APPEND deps horde_${d})
  endforeach()
  # fmt is in the public headers' vocabulary (Status messages are built with it
  # in templates); everything else stays private to the layer that uses it.
  target_link_libraries(horde_${name} PUBLIC fmt::fmt PRIVATE ${deps} ${L_LIBS})
  set_target_properties(horde_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# Files a layer carries in its binary (cmake/embed.cmake), looked up by base
# name through the functions its HEADER declares. Base names are unique.
function(horde_embed target namespace function header)
  set(out ${PROJECT_BINARY_DIR}/generated/${target}_${function}.cc)
  string(REPLACE ";" "|" list "${ARGN}")
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} "-DFILES=${list}" -DOUTPUT=${out} -DHEADER=${header}
            -DNAMESPACE=${namespace} -DNAME=${function}
            -P ${PROJECT_SOURCE_DIR}/cmake/embed.cmake
    DEPENDS ${ARGN} ${PROJECT_SOURCE_DIR}/cmake/embed.cmake
    COMMENT "Embedding ${function} files in ${target}"
    VERBATIM)
  target_sources(${target} PRIVATE ${out})
endfunction()

horde_layer(util LIBS Threads::Threads)
horde_layer(state DEPS util)
horde_layer(features DEPS state util)
horde_layer(traces DEPS features state util)
horde_layer(learners DEPS traces features state util)
horde_layer(questions DEPS learners features util
            LIBS muparser::muparser tomlplusplus::tomlplusplus)
horde_layer(engine DEPS questions learners traces features state util LIBS Threads::Threads)
horde_layer(robots DEPS util LIBS mujoco::mujoco)
horde_layer(streams DEPS robots learners features util LIBS nlohmann_json::nlohmann_json)
horde_layer(report DEPS util LIBS nlohmann_json::nlohmann_json)
horde_layer(run DEPS engine streams robots report questions learners features state util
            LIBS nlohmann_json::nlohmann_json)
# (The experiments are split by concern, one folder each: src/experiments/NAME/.)
horde_layer(experiments DEPS run engine streams robots report questions learners traces
            features state util LIBS nlohmann_json::nlohmann_json Threads::Threads)

file(GLOB HORDE_ROBOT_MODELS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/robots/models/*.xml)
horde_embed(horde_robots horde model_file robots/models.h ${HORDE_ROBOT_MODELS})
horde_embed(horde_report horde report_script report/scripts.h
            ${PROJECT_SOURCE_DIR}/src/report/plot.py)
# The shipped horde, experiment and sweep files: `horde run`'s default horde,
# the experiments' files and the Python module's built-in hordes, so that the
# binary and the module work from any directory.
file(GLOB HORDE_SHIPPED_FILES CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/examples/hordes/*.toml
     ${PROJECT_SOURCE_DIR}/examples/experiments/*.toml
     ${PROJECT_SOURCE_DIR}/examples/sweeps/*.toml)
horde_embed(horde_run horde shipped_file horde/run/shipped.h ${HORDE_SHIPPED_FILES})
# The prose of the experiments' reports (src/experiments/report_template.h).
file(GLOB HORDE_REPORT_TEMPLATES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/experiments/templates/*.md)
horde_embed(horde_experiments horde::experiments report_template_file experiments/templates.h
            ${HORDE_REPORT_TEMPLATES})

# The benchmark workloads and the machine measurements `horde bench` and
# bench/ share.
# bench/*_bench.cc are the Google Benchmark programs; the rest of bench/ is
# this library, included as "bench/NAME.h".
file(GLOB HORDE_BENCH_LIB_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*.cc)
list(FILTER HORDE_BENCH_LIB_SOURCES EXCLUDE REGEX ".*_bench\\.cc$")
add_library(horde_benchlib STATIC ${HORDE_BENCH_LIB_SOURCES})
target_include_directories(horde_benchlib PUBLIC ${PROJECT_SOURCE_DIR}/include
                                                 ${PROJECT_SOURCE_DIR})
target_compile_options(horde_benchlib PRIVATE ${HORDE_WARNINGS})
target_link_libraries(horde_benchlib PUBLIC fmt::fmt
                      PRIVATE horde_engine horde_questions horde_learners horde_features
                              horde_util)

# ---- the command-line tool ---------------------------------------------------
file(GLOB HORDE_CLI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/cli/*.cc)
add_executable(horde ${HORDE_CLI_SOURCES})
# -O1: the command's own code parses flags and prints (its speed is in the
# layers, at -O3); -O1 compiles it a third faster.
target_compile_options(horde PRIVATE ${HORDE_WARNINGS} $<$<CONFIG:Release>:-O1>)
target_include_directories(horde PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(horde PRIVATE horde_experiments horde_benchlib horde_run horde_engine
                                    horde_streams horde_robots horde_report horde_questions
                                    horde_learners horde_traces horde_features horde_state
                                    horde_util CLI11::CLI11 spdlog::spdlog
                                    nlohmann_json::nlohmann_json)
# CLI11 is header-only and heavy: parsed once for every subcommand's file.
target_precompile_headers(horde PRIVATE <CLI/CLI.hpp> <fmt/format.h> <string> <vector>)

# ---- tests -------------------------------------------------------------------
if(HORDE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # What every test binary shares: small vectors, running commands, the
  # reference data of tests/data/.
  file(GLOB HORDE_TEST_SUPPORT CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/support/*.cc)
  add_library(horde_test_support STATIC ${HORDE_TEST_SUPPORT})
  target_include_directories(horde_test_support PUBLIC ${PROJECT_SOURCE_DIR}/tests
                                                       ${PROJECT_SOURCE_DIR}/src)
  target_compile_options(horde_test_support PRIVATE ${HORDE_WARNINGS})
  target_compile_definitions(horde_test_support PRIVATE
      HORDE_BINARY="$<TARGET_FILE:horde>" HORDE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(horde_test_support PUBLIC horde_features GTest::gtest Eigen3::Eigen)

  # One test binary per layer, linking that layer (and, through it, those
  # below): a learner test does not link MuJoCo or the experiments.
  # horde_layer_tests(DIR LAYER...)
  set(HORDE_TEST_BINARIES)
  function(horde_layer_tests dir)
    file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/${dir}/*_test.cc)
    if(NOT sources)
      message(FATAL_ERROR "tests/${dir}/ has no *_test.cc")
    endif()
    set(target horde_${dir}_tests)
    add_executable(${target} ${sources})
    # -O1 for the test code in Release: it compiles up to a third faster than
    # -O3, and the time tests take is spent in the layers, which stay at -O3.
    target_compile_options(${target} PRIVATE ${HORDE_WARNINGS} $<$<CONFIG:Release>:-O1>)
    target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/src
                                                 ${PROJECT_SOURCE_DIR}/tests)
    set(libs)
    foreach(l IN LISTS ARGN)
      list(APPEND libs horde_${l})
    endforeach()
    target_link_libraries(${target} PRIVATE ${libs} horde_test_support GTest::gtest
                                            GTest::gtest_main GTest::gmock)
    target_compile_definitions(${target} PRIVATE HORDE_BINARY="$<TARGET_FILE:horde>"
                                                 HORDE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    # Every test file parses GoogleTest and the same standard headers: parsed
    # once for all test binaries (docs/performance.md).
    if(dir STREQUAL "state")
      target_precompile_headers(${target} PRIVATE <gtest/gtest.h> <algorithm> <cmath>
                                <filesystem> <map> <memory> <span> <string> <vector>)
    else()
      target_precompile_headers(${target} REUSE_FROM horde_state_tests)
    endif()
    # ctest runs the Release build's tests; the sanitizer build's are run by
    # shards (scripts/test.sh), so listing them for ctest would only cost time.
    if(NOT HORDE_SANITIZE)
      gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60
                           PROPERTIES ENVIRONMENT "HORDE_BINARY=$<TARGET_FILE:horde>"
                                      LABELS ${dir})
    endif()
    set(HORDE_TEST_BINARIES ${HORDE_TEST_BINARIES} ${target} PARENT_SCOPE)
  endfunction()
  horde_layer_tests(state state util)
  horde_layer_tests(features features state util)
  horde_layer_tests(traces traces features state util)
  horde_layer_tests(learners learners traces features state util)
  horde_layer_tests(questions questions learners features util)
  horde_layer_tests(engine engine questions learners traces features state util)
  horde_layer_tests(robots robots util)
  horde_layer_tests(streams streams robots learners features util)
  horde_layer_tests(report report util)
  horde_layer_tests(run run engine streams robots report questions learners features state
                    util)
  horde_layer_tests(experiments experiments run engine streams robots report questions
                    learners traces features state util)
  horde_layer_tests(bench benchlib engine questions learners features util)
  horde_layer_tests(cli experiments run engine streams robots report questions learners traces
                    features state util)
  # The fuzz targets (tests/fuzz/, docs/robustness.md): a short run of each
  # in the suite, and horde_fuzz TARGET --seconds S --seed N for long runs.
  horde_layer_tests(fuzz engine streams robots questions learners traces features state util)
  target_sources(horde_fuzz_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_targets.cc)
  add_executable(horde_fuzz ${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_main.cc
                            ${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_targets.cc)
  target_compile_options(horde_fuzz PRIVATE ${HORDE_WARNINGS})
  target_include_directories(horde_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/src)
  target_compile_definitions(horde_fuzz PRIVATE HORDE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(horde_fuzz PRIVATE horde_engine horde_streams horde_robots horde_questions
                                           horde_learners horde_traces horde_features horde_state
                                           horde_util)
  foreach(t IN LISTS HORDE_TEST_BINARIES)
    add_dependencies(${t} horde)
  endforeach()
  # The list scripts/test.sh runs under the sanitizers.
  string(REPLACE ";" "\n" tests_list "${HORDE_TEST_BINARIES}")
  file(GENERATE OUTPUT ${PROJECT_BINARY_DIR}/test-binaries.txt CONTENT "${tests_list}\n")

  # The layers link only downward: a lower layer that calls a higher one must
  # fail to link, and the same call from the right layer must link.
  add_subdirectory(tests/layering)

  # Every tracked file stays inside the repository and speaks of the project
  # alone (scripts/check-repository.py); every include respects the layers
  # (scripts/check-layers.py); every C++ file is formatted as .clang-format
  # says (scripts/check-format.py).
  add_test(NAME repository.check
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/check-repository.py
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  add_test(NAME repository.layers
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/check-layers.py
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  add_test(NAME repository.format
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/check-format.py
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endif()

# ---- benchmarks --------------------------------------------------------------
if(HORDE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB HORDE_BENCH_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*_bench.cc)
  add_executable(horde_bench ${HORDE_BENCH_SOURCES})
  target_compile_options(horde_bench PRIVATE ${HORDE_WARNINGS})
  target_include_directories(horde_bench PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(horde_bench PRIVATE horde_benchlib horde_engine horde_questions
                                            horde_learners horde_traces horde_features
                                            horde_state horde_util benchmark::benchmark)
endif()

# ---- the Python module -------------------------------------------------------
# `import horde` from Debian's Python: a pybind11 module over the layers,
# written to ${PROJECT_BINARY_DIR}/python (docs/python.md). Not built with
# HORDE_SANITIZE: an extension module under AddressSanitizer needs libasan
# preloaded into the interpreter itself.
if(HORDE_BUILD_PYTHON AND HORDE_SANITIZE)
  message(STATUS "horde: the Python module is not built under HORDE_SANITIZE (docs/python.md)")
elseif(HORDE_BUILD_PYTHON)
  find_package(Python COMPONENTS Interpreter Development REQUIRED)
  find_package(pybind11 CONFIG REQUIRED)
  file(GLOB HORDE_PYTHON_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/python/*.cc)
  # NO_EXTRAS: no link-time optimisation, which would lengthen every build.
  pybind11_add_module(horde_python NO_EXTRAS ${HORDE_PYTHON_SOURCES})
  set_target_properties(horde_python PROPERTIES OUTPUT_NAME horde
                        LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
  # -O2: pybind11 code is slow to compile and its speed is in the library.
  # -Wno-null-dereference: g++ 12 reports pybind11's own clear_patients()
  # (detail/class.h), inlined into every module file, as a null dereference.
  target_compile_options(horde_python PRIVATE ${HORDE_WARNINGS} -Wno-null-dereference
                                              $<$<CONFIG:Release>:-O2>)
  target_include_directories(horde_python PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(horde_python PRIVATE horde_experiments horde_run horde_engine
                                             horde_streams horde_robots horde_report
                                             horde_questions horde_learners horde_traces
                                             horde_features horde_state horde_util)
  # The library's symbols stay inside the module.
  target_link_options(horde_python PRIVATE -Wl,--exclude-libs,ALL)
  if(HORDE_BUILD_TESTS)
    file(GLOB HORDE_PYTHON_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/python/test_*.py)
    foreach(test_file ${HORDE_PYTHON_TESTS})
      get_filename_component(test_name ${test_file} NAME_WE)
      add_test(NAME python.${test_name}
               COMMAND ${Python_EXECUTABLE} -m pytest ${test_file} -q -p no:cacheprovider
               WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
      set_tests_properties(python.${test_name} PROPERTIES ENVIRONMENT
          "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;HORDE_BINARY=$<TARGET_FILE:horde>")
    endforeach()
  endif()
endif()

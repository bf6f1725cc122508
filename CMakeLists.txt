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

# Warnings are errors in project code only (dependencies are included as SYSTEM).
set(HORDE_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
    -Wold-style-cast -Wcast-align -Woverloaded-virtual -Wnull-dereference -Werror
    # g++ 12 warns on designated initializers that leave defaulted members out,
    # which is how Transition{.x_t = x, ...} is meant to be written.
    -Wno-missing-field-initializers)
if(HORDE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  # Not position-independent: at -O0, UBSan's check descriptors give the
  # test binary 115 MB of data and 2.8 million dynamic relocations, which a
  # PIE resolves at every start (0.5 s for `horde --help`; the CLI tests start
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

# ---- the library: every concept folder under src/ --------------------------
file(GLOB_RECURSE HORDE_SOURCES CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/src/*.cc)
# The command line is the executable's, not the library's.
list(FILTER HORDE_SOURCES EXCLUDE REGEX ".*/src/cli/.*")
# The Python bindings are a module of their own (the block at the end).
list(FILTER HORDE_SOURCES EXCLUDE REGEX ".*/src/python/.*")
# Files the binary carries (src/util/embedded.h): the robots' MJCF models, the
# default horde of `horde run` and the report script.
# The experiments' horde and sweep files and the plotting script are embedded
# too (docs/experiments.md). Base names must be unique across these folders.
file(GLOB HORDE_EMBEDDED_FILES CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/src/robots/models/*.xml
     ${PROJECT_SOURCE_DIR}/examples/hordes/*.toml
     ${PROJECT_SOURCE_DIR}/examples/experiments/*.toml
     ${PROJECT_SOURCE_DIR}/examples/sweeps/*.toml
     ${PROJECT_SOURCE_DIR}/src/experiments/*.py)
list(APPEND HORDE_EMBEDDED_FILES ${PROJECT_SOURCE_DIR}/src/cli/report.py)
set(HORDE_EMBEDDED_CC ${PROJECT_BINARY_DIR}/generated/embedded_files.cc)
string(REPLACE ";" "|" HORDE_EMBEDDED_LIST "${HORDE_EMBEDDED_FILES}")
add_custom_command(
  OUTPUT ${HORDE_EMBEDDED_CC}
  COMMAND ${CMAKE_COMMAND} "-DFILES=${HORDE_EMBEDDED_LIST}" -DOUTPUT=${HORDE_EMBEDDED_CC}
          -P ${PROJECT_SOURCE_DIR}/cmake/embed.cmake
  DEPENDS ${HORDE_EMBEDDED_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed.cmake
  COMMENT "Embedding the robot models, the default horde and the report script"
  VERBATIM)
add_library(horde_core STATIC ${HORDE_SOURCES} ${HORDE_EMBEDDED_CC})
target_include_directories(horde_core PUBLIC ${PROJECT_SOURCE_DIR}/include
                                      PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_options(horde_core PRIVATE ${HORDE_WARNINGS})
target_link_libraries(horde_core PUBLIC fmt::fmt nlohmann_json::nlohmann_json
                                        Threads::Threads
                                 PRIVATE spdlog::spdlog muparser::muparser
                                         tomlplusplus::tomlplusplus mujoco::mujoco)
set_target_properties(horde_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

# ---- the command-line tool ---------------------------------------------------
file(GLOB HORDE_CLI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/cli/*.cc)
add_executable(horde ${HORDE_CLI_SOURCES})
target_compile_options(horde PRIVATE ${HORDE_WARNINGS})
target_include_directories(horde PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(horde PRIVATE horde_core CLI11::CLI11 spdlog::spdlog)

# ---- tests -------------------------------------------------------------------
if(HORDE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB_RECURSE HORDE_TEST_SOURCES CONFIGURE_DEPENDS
       ${PROJECT_SOURCE_DIR}/tests/*_test.cc)
  file(GLOB_RECURSE HORDE_TEST_SUPPORT CONFIGURE_DEPENDS
       ${PROJECT_SOURCE_DIR}/tests/support/*.cc)
  add_executable(horde_tests ${HORDE_TEST_SOURCES} ${HORDE_TEST_SUPPORT})
  target_compile_options(horde_tests PRIVATE ${HORDE_WARNINGS})
  target_include_directories(horde_tests PRIVATE ${PROJECT_SOURCE_DIR}/src
                                                 ${PROJECT_SOURCE_DIR}/tests)
  # Every test file parses GoogleTest and the same standard headers: parsed
  # once, they save about 1 s of compiler time per file (docs/performance.md).
  target_precompile_headers(horde_tests PRIVATE <gtest/gtest.h> <algorithm> <cmath>
                            <filesystem> <map> <memory> <span> <string> <vector>)
  target_link_libraries(horde_tests PRIVATE horde_core GTest::gtest GTest::gtest_main
                                            GTest::gmock Eigen3::Eigen)
  target_compile_definitions(horde_tests PRIVATE
      HORDE_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
      HORDE_BINARY="$<TARGET_FILE:horde>"
      HORDE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(horde_tests horde)
  gtest_discover_tests(horde_tests DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "HORDE_BINARY=$<TARGET_FILE:horde>")
endif()

# ---- benchmarks --------------------------------------------------------------
if(HORDE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB HORDE_BENCH_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*.cc)
  if(HORDE_BENCH_SOURCES)
    add_executable(horde_bench ${HORDE_BENCH_SOURCES})
    target_compile_options(horde_bench PRIVATE ${HORDE_WARNINGS})
    target_link_libraries(horde_bench PRIVATE horde_core benchmark::benchmark)
  endif()
endif()

# ---- the Python module (issue 6) ---------------------------------------------
# `import horde` from Debian's Python: a pybind11 module over horde_core,
# written to ${PROJECT_BINARY_DIR}/python (put that on PYTHONPATH;
# docs/python.md). Not built with HORDE_SANITIZE: an extension module under
# AddressSanitizer needs libasan preloaded into the interpreter itself.
option(HORDE_BUILD_PYTHON "Build the Python module horde (pybind11)" ON)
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
  target_link_libraries(horde_python PRIVATE horde_core tomlplusplus::tomlplusplus
                                             muparser::muparser)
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
          "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;HORDE_BINARY=$<TARGET_FILE:horde>;HORDE_SHARED_DIR=${PROJECT_SOURCE_DIR}/../shared")
    endforeach()
  endif()
endif()

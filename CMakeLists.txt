cmake_minimum_required(VERSION 3.25)
project(vircam VERSION 0.1.0 LANGUAGES CXX)

# Options share one prefix and are booleans. Tests, tools and install are on by default only when
# vircam is the top-level project.
set(_vircam_top OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(_vircam_top ON)
endif()
option(VIRCAM_BUILD_TESTS "Build the test suites" ${_vircam_top})
option(VIRCAM_BUILD_TOOLS "Build the vircam command line" ON)
option(VIRCAM_BUILD_BENCHMARKS "Build the benchmarks (need OpenCV)" ${_vircam_top})
option(VIRCAM_WERROR "Treat warnings as errors" OFF)
option(VIRCAM_INSTALL "Install headers, libraries and the CMake package (find_package(vircam))" ${_vircam_top})

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_package(Vulkan REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenImageIO REQUIRED)
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)

# Warnings per target, never global flags.
add_library(vircam_warnings INTERFACE)
target_compile_options(vircam_warnings INTERFACE -Wall -Wextra -Wpedantic $<$<BOOL:${VIRCAM_WERROR}>:-Werror>)

include(cmake/VircamShaders.cmake)
include(cmake/VircamSanitize.cmake)  # VIRCAM_SANITIZE: sanitizers on every target (tools/sanitize.sh)

if(VIRCAM_BUILD_TESTS)
  enable_testing()  # before tools/, whose benchmark registers a smoke test
endif()
add_subdirectory(shaders)
add_subdirectory(engine)
add_subdirectory(host)
include(cmake/VircamPython.cmake)  # VIRCAM_WITH_PYTHON: the Python module (tools/python)
if(VIRCAM_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
if(VIRCAM_INSTALL)
  include(cmake/VircamInstall.cmake)
endif()
if(VIRCAM_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
include(cmake/VircamFuzz.cmake)  # VIRCAM_FUZZ: the parsers' libFuzzer harnesses (tools/fuzz.sh)

# A separate project that uses the *installed* vircam package, the way an application does
# (tests/package/run.cmake installs the build into a temporary prefix and builds this against it).
cmake_minimum_required(VERSION 3.25)
project(vircam_package_test LANGUAGES CXX)

find_package(vircam 0.1 REQUIRED)

# Every installed header in one translation unit: a public header that includes something not
# installed (or not found through the package's dependencies) fails to compile here.
# shaders/shared/ is left out: those headers are meant to be included inside a namespace, by
# engine/core/shared_math.h, which is in the list.
get_target_property(_include vircam::core INTERFACE_INCLUDE_DIRECTORIES)
file(GLOB_RECURSE _headers RELATIVE ${_include} ${_include}/engine/*.h ${_include}/host/*.h)
if(NOT _headers)
  message(FATAL_ERROR "no headers installed under ${_include}")
endif()
set(_text "// Generated: every installed vircam header.\n")
foreach(_h IN LISTS _headers)
  string(APPEND _text "#include \"${_h}\"\n")
endforeach()
file(WRITE ${CMAKE_BINARY_DIR}/all_headers.cpp "${_text}")

add_executable(package_test main.cpp adopt.cpp ${CMAKE_BINARY_DIR}/all_headers.cpp)
target_compile_features(package_test PRIVATE cxx_std_20)
target_compile_options(package_test PRIVATE -Wall -Wextra)
target_link_libraries(package_test PRIVATE vircam::engine vircam::host)

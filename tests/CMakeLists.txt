# Unit tests live next to what they test (foo_test.cpp beside foo.cpp); GPU tests are named
# *_gpu_test.cpp and run on whatever Vulkan device is found (lavapipe in CI) with the Khronos
# validation layer on. End-to-end tests of the CLI are here in tests/.
file(GLOB_RECURSE _all_tests CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/engine/*_test.cpp ${PROJECT_SOURCE_DIR}/host/*_test.cpp
  ${PROJECT_SOURCE_DIR}/tools/*_test.cpp)
set(_gpu_tests ${_all_tests})
list(FILTER _gpu_tests INCLUDE REGEX "_gpu_test\\.cpp$")
set(_unit_tests ${_all_tests})
list(FILTER _unit_tests EXCLUDE REGEX "_gpu_test\\.cpp$")
# host/groundtruth's tests link Open3D (through vircam_groundtruth): their own executable below.
set(_groundtruth_tests ${_unit_tests})
list(FILTER _groundtruth_tests INCLUDE REGEX "/host/groundtruth/")
list(FILTER _unit_tests EXCLUDE REGEX "/host/groundtruth/")

add_library(vircam_test_support STATIC support/test_support.cpp)
target_link_libraries(vircam_test_support PUBLIC vircam_host GTest::gtest nlohmann_json::nlohmann_json)
target_compile_definitions(vircam_test_support PUBLIC
  VIRCAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  VIRCAM_BINARY="$<TARGET_FILE:vircam>")

# OpenCV is an independent reference for the radial-tangential camera model
# (engine/core/camera_opencv_test.cpp); only the unit tests link it.
find_package(OpenCV REQUIRED COMPONENTS core calib3d)
add_executable(vircam_unit_tests ${_unit_tests})
target_link_libraries(vircam_unit_tests PRIVATE vircam_test_support GTest::gtest_main vircam_warnings
  opencv_core opencv_calib3d)
# HDF5's C API writes the hloc files that host/localize/hloc_import_test.cpp reads back.
find_package(PkgConfig REQUIRED)
pkg_check_modules(VIRCAM_HDF5 REQUIRED hdf5)
target_include_directories(vircam_unit_tests SYSTEM PRIVATE ${VIRCAM_HDF5_INCLUDE_DIRS})
target_link_libraries(vircam_unit_tests PRIVATE ${VIRCAM_HDF5_LINK_LIBRARIES})
gtest_discover_tests(vircam_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

add_executable(vircam_groundtruth_tests ${_groundtruth_tests})
target_link_libraries(vircam_groundtruth_tests PRIVATE vircam_test_support vircam_groundtruth GTest::gtest_main vircam_warnings)
gtest_discover_tests(vircam_groundtruth_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

add_executable(vircam_gpu_tests ${_gpu_tests} support/gpu_test_main.cpp)
target_link_libraries(vircam_gpu_tests PRIVATE vircam_test_support GTest::gtest vircam_warnings)
gtest_discover_tests(vircam_gpu_tests PROPERTIES LABELS gpu DISCOVERY_TIMEOUT 60)

file(GLOB _e2e_tests CONFIGURE_DEPENDS e2e/*_test.cpp)
add_executable(vircam_e2e_tests ${_e2e_tests})
add_dependencies(vircam_e2e_tests vircam)
target_link_libraries(vircam_e2e_tests PRIVATE vircam_test_support GTest::gtest_main vircam_warnings)
gtest_discover_tests(vircam_e2e_tests PROPERTIES LABELS e2e DISCOVERY_TIMEOUT 60)

# The installed package (cmake/VircamInstall.cmake) used from a separate project: tests/package.
if(VIRCAM_INSTALL)
  set(_package_python "")
  if(VIRCAM_WITH_PYTHON)
    set(_package_python -DPYTHON=${Python_EXECUTABLE})
  endif()
  add_test(NAME package.install_and_use
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                   -DWORK_DIR=${PROJECT_BINARY_DIR}/package_test ${_package_python}
                   -P ${PROJECT_SOURCE_DIR}/tests/package/run.cmake)
  set_tests_properties(package.install_and_use PROPERTIES LABELS package)
endif()

# The OpenGV AVX guard (host/localize/opengv_avx_guard.h) must stop an AVX build of the OpenGV files.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  add_test(NAME opengv_avx_guard
           COMMAND ${CMAKE_CXX_COMPILER} -mavx -fsyntax-only -x c++ ${PROJECT_SOURCE_DIR}/host/localize/opengv_avx_guard.h)
  set_tests_properties(opengv_avx_guard PROPERTIES LABELS unit WILL_FAIL TRUE)
  add_test(NAME opengv_avx_guard_without_avx
           COMMAND ${CMAKE_CXX_COMPILER} -fsyntax-only -x c++ ${PROJECT_SOURCE_DIR}/host/localize/opengv_avx_guard.h)
  set_tests_properties(opengv_avx_guard_without_avx PROPERTIES LABELS unit)
endif()

# The layer rule (docs/architecture.md, Layers): every #include "..." checked against the doc's
# table, and a forbidden one (injected as if appended to a core header) caught with file:line.
if(NOT Python_EXECUTABLE)
  find_program(Python_EXECUTABLE NAMES python3)
endif()
if(NOT Python_EXECUTABLE)
  message(WARNING "python3 not found: ctest layers (tests/check_layers.py) is not registered")
else()
  add_test(NAME layers COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py --root ${PROJECT_SOURCE_DIR})
  add_test(NAME layers_catch_an_upward_include
           COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py --root ${PROJECT_SOURCE_DIR}
                   "--inject=engine/core/rotation.h:#include \"engine/ops/remap.h\"")
  set_tests_properties(layers layers_catch_an_upward_include PROPERTIES LABELS unit)
  set_tests_properties(layers_catch_an_upward_include PROPERTIES
    PASS_REGULAR_EXPRESSION "engine/core/rotation.h:[0-9]+: #include \"engine/ops/remap.h\" reaches layer 'ops' .*but layer 'core' may include only its own files and shared math")
endif()

# tools/slurm/vircam_array.sh on a single-node Slurm the test starts (root, slurm-wlm + munge);
# skipped (exit 77, the reason printed) where Slurm cannot run.
add_test(NAME slurm.vircam_array COMMAND bash ${PROJECT_SOURCE_DIR}/tools/slurm/vircam_array_test.sh $<TARGET_FILE:vircam>)
set_tests_properties(slurm.vircam_array PROPERTIES LABELS slurm SKIP_RETURN_CODE 77 TIMEOUT 300)

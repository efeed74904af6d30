# The parser fuzz harnesses (tests/fuzz, docs/reliability.md "Fuzzing").
#
# VIRCAM_FUZZ=ON (with CMAKE_CXX_COMPILER=clang++-14; tools/fuzz.sh builds build-fuzz this way):
# the libFuzzer harnesses, vircam_fuzz_<input>, and the target vircam_fuzzers that builds them all.
# vircam_core and the few host files the parsers live in are compiled with
# -fsanitize=fuzzer-no-link,address,undefined; nothing that needs Vulkan or the shaders is built
# (the Vulkan and shader targets are still defined, but no fuzz target depends on them).
#
# Every build with tests (gcc included): each harness is also linked with a plain driver
# (tests/fuzz/replay_main.cpp) and a ctest, fuzz.<input>, replays its seed corpus and its crash
# regressions (tests/fuzz/corpus/<input>/, tests/fuzz/regressions/<input>/) through it, so an input
# that once crashed keeps being tried in CI without clang.
option(VIRCAM_FUZZ "Build the libFuzzer harnesses of the parsers (clang; tools/fuzz.sh)" OFF)

set(VIRCAM_FUZZ_HARNESSES camera_file pose pairs hloc_h5 gltf mesh image cli_spec lidar_ply)
set(_vircam_fuzz_dir ${PROJECT_SOURCE_DIR}/tests/fuzz)

# The host-layer files the harnesses reach (the rest of vircam_host needs Vulkan).
set(_vircam_fuzz_host_sources
  host/dataset/loc360.cpp host/dataset/pairs.cpp host/dataset/pose.cpp
  host/io/atomic_file.cpp host/io/image_io.cpp
  host/jobs/shard.cpp
  host/lidar/lidar_ply.cpp
  host/localize/hloc_import.cpp
  host/stream/byte_size.cpp
  host/synth/scene_gltf.cpp
  host/metrics/eval_args.cpp)
list(TRANSFORM _vircam_fuzz_host_sources PREPEND ${PROJECT_SOURCE_DIR}/)
# Found again here: host/ and engine/ found them in their own directory scopes.
find_package(TinyGLTF REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(VIRCAM_HDF5 REQUIRED hdf5)

if(VIRCAM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "VIRCAM_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  if(VIRCAM_SANITIZE AND NOT VIRCAM_SANITIZE STREQUAL "OFF")
    message(FATAL_ERROR "VIRCAM_FUZZ brings its own sanitizers: configure it without VIRCAM_SANITIZE")
  endif()
  # -fno-sanitize-recover: a UBSan report is a crash that libFuzzer keeps, not a line it ignores.
  set(_vircam_fuzz_flags -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g)

  target_compile_options(vircam_core PRIVATE -fsanitize=fuzzer-no-link ${_vircam_fuzz_flags})

  add_library(vircam_fuzz_parsers STATIC ${_vircam_fuzz_host_sources})
  target_compile_options(vircam_fuzz_parsers PRIVATE -fsanitize=fuzzer-no-link ${_vircam_fuzz_flags})
  target_link_libraries(vircam_fuzz_parsers PUBLIC vircam_core OpenImageIO::OpenImageIO
                        PRIVATE nlohmann_json::nlohmann_json TinyGLTF::TinyGLTF vircam_warnings)
  target_include_directories(vircam_fuzz_parsers SYSTEM PUBLIC ${VIRCAM_HDF5_INCLUDE_DIRS})
  target_link_libraries(vircam_fuzz_parsers PUBLIC ${VIRCAM_HDF5_LINK_LIBRARIES})

  add_custom_target(vircam_fuzzers)
  foreach(_h IN LISTS VIRCAM_FUZZ_HARNESSES)
    add_executable(vircam_fuzz_${_h} ${_vircam_fuzz_dir}/${_h}_fuzz.cpp)
    target_compile_options(vircam_fuzz_${_h} PRIVATE -fsanitize=fuzzer ${_vircam_fuzz_flags})
    target_link_options(vircam_fuzz_${_h} PRIVATE -fsanitize=fuzzer ${_vircam_fuzz_flags})
    target_link_libraries(vircam_fuzz_${_h} PRIVATE vircam_fuzz_parsers vircam_warnings)
    add_dependencies(vircam_fuzzers vircam_fuzz_${_h})
  endforeach()

  # The unit tests of the same core and parser files, under the same AddressSanitizer +
  # UndefinedBehaviorSanitizer build: they cost only their own sources here, so CI runs them
  # (tools/fuzz.sh) where the whole sanitized suite (tools/sanitize.sh) would not fit its time.
  find_package(GTest REQUIRED)
  set(_vircam_sanitized_unit_tests
    engine/core/bvh_test.cpp engine/core/camera_cube_test.cpp engine/core/camera_file_test.cpp
    engine/core/camera_registry_test.cpp engine/core/camera_test.cpp engine/core/mesh_io_test.cpp
    engine/core/number_list_test.cpp engine/core/rotation_test.cpp engine/core/scene_io_test.cpp
    engine/core/scene_test.cpp
    host/dataset/loc360_test.cpp host/dataset/pairs_test.cpp host/dataset/pose_test.cpp
    host/io/atomic_file_test.cpp host/io/image_io_test.cpp host/jobs/shard_test.cpp
    host/metrics/eval_args_test.cpp
    tests/support/test_support.cpp)
  list(TRANSFORM _vircam_sanitized_unit_tests PREPEND ${PROJECT_SOURCE_DIR}/)
  add_executable(vircam_sanitized_unit_tests ${_vircam_sanitized_unit_tests})
  target_compile_options(vircam_sanitized_unit_tests PRIVATE ${_vircam_fuzz_flags})
  target_link_options(vircam_sanitized_unit_tests PRIVATE ${_vircam_fuzz_flags})
  target_compile_definitions(vircam_sanitized_unit_tests PRIVATE
    VIRCAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" VIRCAM_BINARY="vircam-is-not-built-here")
  target_link_libraries(vircam_sanitized_unit_tests PRIVATE vircam_fuzz_parsers GTest::gtest_main
    nlohmann_json::nlohmann_json vircam_warnings)
elseif(VIRCAM_BUILD_TESTS)
  foreach(_h IN LISTS VIRCAM_FUZZ_HARNESSES)
    add_executable(vircam_fuzz_${_h}_replay ${_vircam_fuzz_dir}/${_h}_fuzz.cpp ${_vircam_fuzz_dir}/replay_main.cpp)
    target_link_libraries(vircam_fuzz_${_h}_replay PRIVATE vircam_host vircam_warnings)
    set(_inputs)
    foreach(_d corpus regressions)
      if(IS_DIRECTORY ${_vircam_fuzz_dir}/${_d}/${_h})
        list(APPEND _inputs ${_vircam_fuzz_dir}/${_d}/${_h})
      endif()
    endforeach()
    add_test(NAME fuzz.${_h} COMMAND vircam_fuzz_${_h}_replay ${_inputs})
    set_tests_properties(fuzz.${_h} PROPERTIES LABELS unit)
  endforeach()
  target_include_directories(vircam_fuzz_hloc_h5_replay SYSTEM PRIVATE ${VIRCAM_HDF5_INCLUDE_DIRS})
  target_link_libraries(vircam_fuzz_hloc_h5_replay PRIVATE ${VIRCAM_HDF5_LINK_LIBRARIES})
endif()

# Benchmarks: vircam against the tools a user would otherwise pick, in one process, printing ratios. Results and how to run them: docs/performance.md.
find_package(OpenCV REQUIRED COMPONENTS core imgproc)

add_executable(vircam_bench_remap remap_bench.cpp)
target_link_libraries(vircam_bench_remap PRIVATE vircam_host opencv_core opencv_imgproc Threads::Threads vircam_warnings)
# Where to look for the default input panorama (assets/panoramas/).
target_compile_definitions(vircam_bench_remap PRIVATE VIRCAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# A smoke test: one frame per case; fails if vircam's output and OpenCV's disagree (PSNR < 35 dB).
# (ctest sees it only where testing is enabled before tools/ is read.)
if(VIRCAM_BUILD_TESTS)
  add_test(NAME bench_remap_smoke COMMAND vircam_bench_remap --frames 1 --warmup 0)
  set_tests_properties(bench_remap_smoke PROPERTIES LABELS "gpu;bench" TIMEOUT 300)
  # The --aa section on a 1024-wide panorama, 3 frames.
  add_test(NAME bench_remap_aa_smoke COMMAND vircam_bench_remap --aa --quick)
  set_tests_properties(bench_remap_aa_smoke PROPERTIES LABELS "gpu;bench" TIMEOUT 300)
endif()

# The C++ side of python_remap_bench.py (Python vs the C++ API on one batch, docs/performance.md).
add_executable(vircam_bench_batch batch_bench.cpp)
target_link_libraries(vircam_bench_batch PRIVATE vircam_engine vircam_warnings)
if(VIRCAM_BUILD_TESTS AND TARGET vircam_python)
  add_test(NAME bench_python_smoke
           COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python_remap_bench.py --quick
                   --cpp $<TARGET_FILE:vircam_bench_batch>)
  set_tests_properties(bench_python_smoke PROPERTIES LABELS "bench;python"
                       ENVIRONMENT "PYTHONPATH=$<TARGET_FILE_DIR:vircam_python>;PYTHONDONTWRITEBYTECODE=1")
  if(VIRCAM_SANITIZE_PYTHON_ENVIRONMENT)  # cmake/VircamSanitize.cmake: ASan's runtime preloaded
    set_tests_properties(bench_python_smoke PROPERTIES ENVIRONMENT_MODIFICATION "${VIRCAM_SANITIZE_PYTHON_ENVIRONMENT}")
  endif()
endif()

# vircam crop's pipeline against its stages measured alone (issue 3); docs/performance.md.
add_executable(vircam_bench_crop crop_bench.cpp)
target_link_libraries(vircam_bench_crop PRIVATE vircam_host nlohmann_json::nlohmann_json Threads::Threads vircam_warnings)
if(VIRCAM_BUILD_TESTS)
  add_test(NAME bench_crop_smoke COMMAND vircam_bench_crop --quick)
  set_tests_properties(bench_crop_smoke PROPERTIES LABELS "gpu;bench" TIMEOUT 300)
endif()

# Pose solver vs plain OpenGV RANSAC (docs/performance.md). No OpenGV header here: the baseline
# lives in host/localize/pose_solver.cpp, the one place compiled for OpenGV's ABI.
add_executable(vircam_bench_pose pose_bench.cpp)
target_link_libraries(vircam_bench_pose PRIVATE vircam_host vircam_warnings)
if(VIRCAM_BUILD_TESTS)
  add_test(NAME bench_pose_smoke COMMAND vircam_bench_pose --quick)
  set_tests_properties(bench_pose_smoke PROPERTIES LABELS "unit;bench" TIMEOUT 120)
endif()

# Ray-mesh depth against Embree (Debian's libembree-dev; the benchmark is the only user).
find_package(embree 3 QUIET)
if(embree_FOUND)
  add_executable(vircam_bench_depth depth_bench.cpp)
  target_link_libraries(vircam_bench_depth PRIVATE vircam_engine embree Threads::Threads vircam_warnings)
  if(VIRCAM_BUILD_TESTS)
    # Smoke test: a small scene and image; fails if vircam and Embree see different depth.
    add_test(NAME bench_depth_smoke COMMAND vircam_bench_depth --quick)
    set_tests_properties(bench_depth_smoke PROPERTIES LABELS "gpu;bench" TIMEOUT 300)
    # A --variant folder without raycast.spv is refused (it would time the built-in kernel twice).
    add_test(NAME bench_depth_variant_missing COMMAND vircam_bench_depth --quick --variant ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(bench_depth_variant_missing PROPERTIES LABELS "bench" PASS_REGULAR_EXPRESSION "no raycast.spv in that folder")
  endif()
else()
  message(STATUS "Embree 3 not found: vircam_bench_depth is not built (apt-get install libembree-dev)")
endif()

# The antialiasing quality table (docs/performance.md, "Antialiasing"): PSNR of each filter against
# an analytic ground truth, temporal stability, and the figures of docs/images/aa_*.png.
add_executable(vircam_quality_aa aa_quality.cpp)
target_link_libraries(vircam_quality_aa PRIVATE vircam_host Threads::Threads vircam_warnings)

# vircam crop against FFmpeg's v360 filter on the same crops (Debian's ffmpeg, a benchmark-only
# dependency in tools/setup.sh); the smoke run fails if the two outputs are not the same views.
if(VIRCAM_BUILD_TESTS)
  add_test(NAME bench_v360_smoke COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/v360_bench.sh --quick --vircam $<TARGET_FILE:vircam>)
  set_tests_properties(bench_v360_smoke PROPERTIES LABELS "gpu;bench" TIMEOUT 300 SKIP_RETURN_CODE 77)
endif()

# The GPU check (docs/performance.md, "GPU check"): every benchmark above on the chosen device, one
# table; here in its CI-sized form (--quick), which only shows that every step runs and fills it.
if(VIRCAM_BUILD_TESTS AND TARGET vircam_bench_depth)
  add_test(NAME bench_gpu_check_smoke COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/gpu_check.sh --quick --build ${CMAKE_BINARY_DIR})
  set_tests_properties(bench_gpu_check_smoke PROPERTIES LABELS "gpu;bench" TIMEOUT 600
    PASS_REGULAR_EXPRESSION "\\| render [0-9]+ x equirect")
endif()

# The retrieval benchmark (docs/localization.md, "A harder retrieval benchmark") at its smallest:
# one seed of a tiny concourse through the three modes with both descriptors, and the table.
if(VIRCAM_BUILD_TESTS AND TARGET vircam_python)
  add_test(NAME bench_retrieval_smoke
           COMMAND env FRAMES=4 WIDTH=128 QUERIES=1 CROPS=1
                   bash ${CMAKE_CURRENT_SOURCE_DIR}/retrieval_bench.sh ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/retrieval_smoke 0)
  set_tests_properties(bench_retrieval_smoke PROPERTIES LABELS "gpu;bench;python" TIMEOUT 300)
  if(VIRCAM_SANITIZE_PYTHON_ENVIRONMENT)
    set_tests_properties(bench_retrieval_smoke PROPERTIES ENVIRONMENT_MODIFICATION "${VIRCAM_SANITIZE_PYTHON_ENVIRONMENT}")
  endif()
endif()

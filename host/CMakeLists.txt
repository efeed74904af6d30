# host: CPU side (image IO, datasets, streaming, localization, metrics). Above engine.
file(GLOB_RECURSE _host_sources CONFIGURE_DEPENDS *.cpp)
list(FILTER _host_sources EXCLUDE REGEX "_test\\.cpp$")
# host/groundtruth is its own library (it links Open3D): added below.
list(FILTER _host_sources EXCLUDE REGEX "/groundtruth/")
add_library(vircam_host STATIC ${_host_sources})
add_library(vircam::host ALIAS vircam_host)
target_link_libraries(vircam_host PUBLIC vircam_engine OpenImageIO::OpenImageIO PRIVATE nlohmann_json::nlohmann_json vircam_warnings)
# OpenCV: drawing the evaluation plots (host/metrics), local features (host/localize).
find_package(OpenCV REQUIRED COMPONENTS core imgproc features2d)
target_link_libraries(vircam_host PRIVATE opencv_core opencv_imgproc opencv_features2d)
# OpenGV (host/localize): Debian's libopengv is built for plain x86-64 (16-byte Eigen alignment);
# the files that include it are kept off AVX whatever flags the build adds, and
# host/localize/opengv_avx_guard.h stops the build if AVX gets through (ctest opengv_avx_guard).
find_package(opengv REQUIRED)
target_link_libraries(vircam_host PRIVATE opengv)
set(VIRCAM_OPENGV_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/localize/pose_solver.cpp)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set_source_files_properties(${VIRCAM_OPENGV_SOURCES} PROPERTIES COMPILE_OPTIONS "-mno-avx")
endif()
# tinygltf: writing the synthetic scenes as glTF (host/synth/scene_gltf.h).
find_package(TinyGLTF REQUIRED)
target_link_libraries(vircam_host PRIVATE TinyGLTF::TinyGLTF)
# HDF5 (host/localize/hloc_import): hloc's features and matches files. Linked by path, not by an
# imported target, so the installed package needs no find_dependency for it.
# (pkg-config, as CMake's FindHDF5 needs the C language enabled.)
find_package(PkgConfig REQUIRED)
pkg_check_modules(VIRCAM_HDF5 REQUIRED hdf5)
target_include_directories(vircam_host SYSTEM PRIVATE ${VIRCAM_HDF5_INCLUDE_DIRS})
target_link_libraries(vircam_host PRIVATE ${VIRCAM_HDF5_LINK_LIBRARIES})
set_target_properties(vircam_host PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_subdirectory(groundtruth)

# host/groundtruth: registration (ICP) and TSDF meshing of lidar scans, with trajectory error
# (docs/ground_truth.md). Its own library so that only what needs Open3D links it (the vircam
# binary and the groundtruth tests); Open3D's headers stay inside registration.cpp and tsdf.cpp.
find_package(Open3D REQUIRED)
# Global: its link options reach the targets that link vircam_groundtruth, in other folders.
set_target_properties(Open3D::Open3D PROPERTIES IMPORTED_GLOBAL TRUE)
file(GLOB _gt_sources CONFIGURE_DEPENDS *.cpp)
list(FILTER _gt_sources EXCLUDE REGEX "_test\\.cpp$")
add_library(vircam_groundtruth STATIC ${_gt_sources})
target_link_libraries(vircam_groundtruth PUBLIC vircam_host PRIVATE Open3D::Open3D nlohmann_json::nlohmann_json vircam_warnings)
# Debian's libOpen3D is built for plain x86-64 (16-byte Eigen alignment): the files that include
# it stay off AVX whatever flags the build adds (as host/localize's OpenGV file does).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set_source_files_properties(registration.cpp tsdf.cpp PROPERTIES COMPILE_OPTIONS "-mno-avx")
endif()

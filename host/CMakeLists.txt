# host: CPU side (image IO, datasets, streaming, localization, metrics). Above engine.
file(GLOB_RECURSE _host_sources CONFIGURE_DEPENDS *.cpp)
list(FILTER _host_sources EXCLUDE REGEX "_test\\.cpp$")
add_library(vircam_host STATIC ${_host_sources})
add_library(vircam::host ALIAS vircam_host)
target_link_libraries(vircam_host PUBLIC vircam_engine OpenImageIO::OpenImageIO PRIVATE nlohmann_json::nlohmann_json vircam_warnings)
# OpenCV: drawing the evaluation plots (host/metrics), local features (host/localize).
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
target_link_libraries(vircam_host PRIVATE opencv_core opencv_imgproc)
set_target_properties(vircam_host PROPERTIES POSITION_INDEPENDENT_CODE ON)

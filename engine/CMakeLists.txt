# Layers (docs/architecture.md): core (no Vulkan) -> gpu (Vulkan) -> ops (GPU operations + CPU
# references). Each layer is its own library so a lower one cannot link against a higher one.
file(GLOB_RECURSE _core_sources CONFIGURE_DEPENDS core/*.cpp)
file(GLOB_RECURSE _gpu_sources CONFIGURE_DEPENDS gpu/*.cpp ops/*.cpp)
list(FILTER _core_sources EXCLUDE REGEX "_test\\.cpp$")
list(FILTER _gpu_sources EXCLUDE REGEX "_test\\.cpp$")

add_library(vircam_core STATIC ${_core_sources})
add_library(vircam::core ALIAS vircam_core)
target_include_directories(vircam_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_compile_features(vircam_core PUBLIC cxx_std_20)
target_link_libraries(vircam_core PUBLIC Eigen3::Eigen PRIVATE yaml-cpp nlohmann_json::nlohmann_json vircam_warnings)
set_target_properties(vircam_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(vircam_engine STATIC ${_gpu_sources} $<TARGET_OBJECTS:vircam_shaders>)
add_library(vircam::engine ALIAS vircam_engine)
target_link_libraries(vircam_engine PUBLIC vircam_core Vulkan::Vulkan Threads::Threads PRIVATE vircam_warnings)
set_target_properties(vircam_engine PROPERTIES POSITION_INDEPENDENT_CODE ON)

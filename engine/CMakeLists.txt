# Layers (docs/architecture.md): core (no Vulkan) -> gpu (Vulkan) -> ops (GPU operations + CPU
# references). core is its own library; gpu and ops are one, vircam_engine, kept apart by the
# include check (ctest layers).
file(GLOB_RECURSE _core_sources CONFIGURE_DEPENDS core/*.cpp)
file(GLOB_RECURSE _gpu_sources CONFIGURE_DEPENDS gpu/*.cpp ops/*.cpp)
list(FILTER _core_sources EXCLUDE REGEX "_test\\.cpp$")
list(FILTER _gpu_sources EXCLUDE REGEX "_test\\.cpp$")

add_library(vircam_core STATIC ${_core_sources})
add_library(vircam::core ALIAS vircam_core)
target_include_directories(vircam_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/vircam>)
target_compile_features(vircam_core PUBLIC cxx_std_20)
target_link_libraries(vircam_core PUBLIC Eigen3::Eigen PRIVATE yaml-cpp nlohmann_json::nlohmann_json vircam_warnings)
set_target_properties(vircam_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
# Meshes (engine/core/mesh_io.h): glTF through tinygltf, PLY / OBJ / ... through assimp.
find_package(TinyGLTF REQUIRED)
find_package(assimp REQUIRED)
target_link_libraries(vircam_core PRIVATE TinyGLTF::TinyGLTF assimp::assimp)
# stb_image (Debian's libstb, which tinygltf decodes with): glTF textures are decoded by vircam's
# callback, which reads the header's size first (engine/core/gltf_load.cpp).
target_link_libraries(vircam_core PRIVATE stb)
# The watertight ray-triangle test needs products left unfused (shaders/shared/bvh_math.h).
set_source_files_properties(core/bvh.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

add_library(vircam_engine STATIC ${_gpu_sources} $<TARGET_OBJECTS:vircam_shaders>)
add_library(vircam::engine ALIAS vircam_engine)
target_link_libraries(vircam_engine PUBLIC vircam_core Vulkan::Vulkan Threads::Threads PRIVATE vircam_warnings)
set_target_properties(vircam_engine PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Camera presets: assets/cameras/<name>.yaml embedded into vircam_core (docs/cameras.md), so an
# installed binary needs no assets/. Editing a preset file re-runs CMake and regenerates the source.
set(_camera_presets 360 pinhole fisheye1 fisheye2 fisheye3)
set(VIRCAM_CAMERA_PRESET_ENTRIES "")
foreach(_name IN LISTS _camera_presets)
  set(_file ${PROJECT_SOURCE_DIR}/assets/cameras/${_name}.yaml)
  file(READ ${_file} _text)
  if(_text MATCHES "\\)vircam_preset\"")
    message(FATAL_ERROR "${_file} contains the raw-string delimiter )vircam_preset\"")
  endif()
  string(APPEND VIRCAM_CAMERA_PRESET_ENTRIES
         "    EmbeddedPreset{\"${_name}\", R\"vircam_preset(${_text})vircam_preset\"},\n")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_file})
endforeach()
configure_file(core/camera_presets.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/camera_presets.cpp @ONLY)
target_sources(vircam_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated/camera_presets.cpp)

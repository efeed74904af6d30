# Every compute shader, compiled at build time and embedded in vircam::engine.
# Add a line here for a new kernel (or a new variant of one, with its defines).
add_library(vircam_shaders OBJECT)
set(_shaders
  #  name            source              defines
  "remap_u8         remap.comp          PIXEL_U8"
  "remap_u16        remap.comp          PIXEL_U16"
  "remap_f32        remap.comp          PIXEL_F32"
  "mip_u8           mip.comp            PIXEL_U8"
  "mip_u16          mip.comp            PIXEL_U16"
  "mip_f32          mip.comp            PIXEL_F32"
  "camera_eval      camera_eval.comp    -"
  "raycast          raycast.comp        -"
  "raycast_rays     raycast_rays.comp   -"
  "render           render.comp         -"
  "test_fill        test_fill.comp      -"
  "bvh_query_test   bvh_query_test.comp -"
  "bvh_packet_test  bvh_packet_test.comp -"
)
set(_includes "")
set(_table "")
foreach(line IN LISTS _shaders)
  string(REGEX REPLACE " +" ";" parts "${line}")
  list(GET parts 0 name)
  list(GET parts 1 src)
  list(GET parts 2 defs)
  if(defs STREQUAL "-")
    set(defs "")
  else()
    string(REPLACE "," ";" defs "${defs}")
  endif()
  vircam_add_shader(vircam_shaders ${name} ${CMAKE_CURRENT_SOURCE_DIR}/${src} DEFINES ${defs})
  string(APPEND _includes "#include \"${name}.spv.h\"\n")
  string(APPEND _table "    {\"${name}\", ${name}_spv, sizeof(${name}_spv) / sizeof(uint32_t)},\n")
endforeach()
configure_file(embedded_shaders.cpp.in ${CMAKE_BINARY_DIR}/shaders/embedded_shaders.cpp @ONLY)
get_property(_headers TARGET vircam_shaders PROPERTY VIRCAM_SHADER_HEADERS)
target_sources(vircam_shaders PRIVATE ${CMAKE_BINARY_DIR}/shaders/embedded_shaders.cpp ${_headers})
target_include_directories(vircam_shaders PRIVATE ${CMAKE_BINARY_DIR}/shaders ${PROJECT_SOURCE_DIR})
target_compile_features(vircam_shaders PRIVATE cxx_std_20)
set_target_properties(vircam_shaders PROPERTIES POSITION_INDEPENDENT_CODE ON)

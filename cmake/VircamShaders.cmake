# vircam_add_shader(TARGET NAME SOURCE [DEFINES d...])
# Compiles a GLSL compute shader with glslangValidator into a C header in the build tree
# (uint32_t array NAME_spv), with a depfile so an edited include rebuilds it. The header is
# embedded by the target's generated registry (see shaders/CMakeLists.txt).
function(vircam_add_shader target name source)
  cmake_parse_arguments(ARG "" "" "DEFINES" ${ARGN})
  set(out_dir ${CMAKE_BINARY_DIR}/shaders)
  set(out ${out_dir}/${name}.spv.h)
  set(dep ${out_dir}/${name}.d)
  set(defs)
  foreach(d IN LISTS ARG_DEFINES)
    list(APPEND defs -D${d})
  endforeach()
  get_filename_component(src_abs ${source} ABSOLUTE)
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${out_dir}
    COMMAND ${GLSLANG_VALIDATOR} -V --target-env vulkan1.2 -S comp -I${PROJECT_SOURCE_DIR}/shaders
            ${defs} --vn ${name}_spv --depfile ${dep} -o ${out} ${src_abs}
    DEPENDS ${src_abs}
    DEPFILE ${dep}
    COMMENT "glslang ${name}"
    VERBATIM)
  set_property(TARGET ${target} APPEND PROPERTY VIRCAM_SHADER_HEADERS ${out})
  set_property(TARGET ${target} APPEND PROPERTY VIRCAM_SHADER_NAMES ${name})
endfunction()

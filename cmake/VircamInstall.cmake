# cmake --install: headers, the static libraries (shaders and camera presets are embedded in
# them), the command line, the Python module, and the CMake package, so that a separate project
# does find_package(vircam REQUIRED) + target_link_libraries(app PRIVATE vircam::engine vircam::host)
# (docs/api.md). Included from the top-level CMakeLists.txt when VIRCAM_INSTALL is on.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(VIRCAM_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/vircam)
set(VIRCAM_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/vircam)  # must match vircam_core's INSTALL_INTERFACE

set_target_properties(vircam_core PROPERTIES EXPORT_NAME core)
set_target_properties(vircam_engine PROPERTIES EXPORT_NAME engine)
set_target_properties(vircam_host PROPERTIES EXPORT_NAME host)
# vircam_warnings is a private, compile-options-only dependency of every library; exported (as
# vircam::warnings, link-only, so it changes nothing downstream) because static libraries export
# their private dependencies, and so a new library that links it privately installs unchanged.
set_target_properties(vircam_warnings PROPERTIES EXPORT_NAME warnings)
install(TARGETS vircam_core vircam_engine vircam_host vircam_warnings EXPORT vircamTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${VIRCAM_INSTALL_INCLUDEDIR})
install(EXPORT vircamTargets NAMESPACE vircam:: DESTINATION ${VIRCAM_INSTALL_CMAKEDIR})

# Headers by folder, globbed at install time, so headers added later are installed without
# touching this file. Sources include them as "engine/core/camera.h", so the tree keeps its shape
# under include/vircam/. Test helpers (*_test*.h) stay behind.
foreach(_dir engine host shaders/shared)
  get_filename_component(_parent ${_dir} DIRECTORY)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${_dir} DESTINATION ${VIRCAM_INSTALL_INCLUDEDIR}/${_parent}
          FILES_MATCHING PATTERN "*.h" PATTERN "*_test*.h" EXCLUDE)
endforeach()

if(TARGET vircam)
  install(TARGETS vircam RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# The packages the config must find again: taken from what the libraries link (so a dependency
# added to engine/ or host/ is found by the installed package without editing this file). A link
# item `Pkg::target` or `name` counts when it came from find_package (config mode leaves
# <Pkg>_DIR in the cache; Vulkan and Threads are CMake's own find modules); OpenCV's opencv_<c>
# targets become one find_dependency(OpenCV COMPONENTS ...). Other items (plain -l libraries) need
# no finding.
set(_vircam_packages "")
set(_vircam_opencv "")
foreach(_target vircam_core vircam_engine vircam_host)
  get_target_property(_links ${_target} LINK_LIBRARIES)
  foreach(_item IN LISTS _links)
    if(_item MATCHES "^vircam" OR _item MATCHES "^\\$<" OR _item MATCHES "^-")
      continue()
    elseif(_item MATCHES "^opencv_(.+)$")
      list(APPEND _vircam_opencv ${CMAKE_MATCH_1})
    else()
      string(REGEX REPLACE "::.*$" "" _pkg "${_item}")
      if(DEFINED CACHE{${_pkg}_DIR} OR _pkg MATCHES "^(Vulkan|Threads)$")
        list(APPEND _vircam_packages ${_pkg})
      endif()
    endif()
  endforeach()
endforeach()
list(REMOVE_DUPLICATES _vircam_packages)
set(VIRCAM_FIND_DEPENDENCIES "")
foreach(_pkg IN LISTS _vircam_packages)
  string(APPEND VIRCAM_FIND_DEPENDENCIES "find_dependency(${_pkg})\n")
endforeach()
if(_vircam_opencv)
  list(REMOVE_DUPLICATES _vircam_opencv)
  list(JOIN _vircam_opencv " " _components)
  string(APPEND VIRCAM_FIND_DEPENDENCIES "find_dependency(OpenCV COMPONENTS ${_components})\n")
endif()

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/vircamConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/cmake/vircamConfig.cmake
                              INSTALL_DESTINATION ${VIRCAM_INSTALL_CMAKEDIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cmake/vircamConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cmake/vircamConfig.cmake ${PROJECT_BINARY_DIR}/cmake/vircamConfigVersion.cmake
        DESTINATION ${VIRCAM_INSTALL_CMAKEDIR})

# The Python module `vircam` (cmake/VircamPython.cmake turns it on). It is built as
# build/tools/python/vircam.<abi>.so; PYTHONPATH=build/tools/python makes `import vircam` find it.
# NO_EXTRAS: no LTO (its serial-compilation note is a warning on every build; the hot loops are in vircam_engine anyway).
# One file per area (bindings.h lists them); array.h: the NumPy conversions several areas take.
pybind11_add_module(vircam_python MODULE NO_EXTRAS
  module.cpp array.cpp camera.cpp device.cpp remap.cpp dataset.cpp localize.cpp metrics.cpp depth.cpp
  sampling.cpp render.cpp lidar.cpp)
set_target_properties(vircam_python PROPERTIES OUTPUT_NAME vircam)
target_link_libraries(vircam_python PRIVATE vircam_host vircam_warnings)

if(VIRCAM_INSTALL)
  include(GNUInstallDirs)
  set(VIRCAM_PYTHON_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages CACHE STRING
      "Where cmake --install puts the Python module, relative to the prefix")
  install(TARGETS vircam_python LIBRARY DESTINATION ${VIRCAM_PYTHON_INSTALL_DIR})
endif()

# Python tests (tools/python/tests, /usr/bin/python3 -m pytest), one ctest per file. They import the
# module just built, compare with the C++ camera models (vircam_camera_grid) and the command line.
if(VIRCAM_BUILD_TESTS)
  add_executable(vircam_camera_grid tests/camera_grid.cpp)
  target_link_libraries(vircam_camera_grid PRIVATE vircam_core vircam_warnings)
  add_executable(vircam_render_ref tests/render_ref.cpp)
  target_link_libraries(vircam_render_ref PRIVATE vircam_host vircam_warnings)
  set(_env
    PYTHONPATH=$<TARGET_FILE_DIR:vircam_python>
    PYTHONDONTWRITEBYTECODE=1
    VIRCAM_CAMERA_GRID=$<TARGET_FILE:vircam_camera_grid>
    VIRCAM_RENDER_REF=$<TARGET_FILE:vircam_render_ref>
    VIRCAM_SOURCE_DIR=${PROJECT_SOURCE_DIR})
  if(VIRCAM_BUILD_TOOLS)  # tools/ is read after this folder: test the option, not the target
    list(APPEND _env VIRCAM_BINARY=$<TARGET_FILE:vircam>)
  endif()
  file(GLOB _py_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py
       ${PROJECT_SOURCE_DIR}/examples/*_test.py ${PROJECT_SOURCE_DIR}/examples/test_*.py
       ${PROJECT_SOURCE_DIR}/examples/*/*_test.py ${PROJECT_SOURCE_DIR}/tools/groundtruth/*_test.py)
  foreach(_test IN LISTS _py_tests)
    get_filename_component(_name ${_test} NAME_WE)
    add_test(NAME python.${_name}
             COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${_test})
    set_tests_properties(python.${_name} PROPERTIES LABELS python ENVIRONMENT "${_env}")
    if(VIRCAM_SANITIZE_PYTHON_ENVIRONMENT)  # cmake/VircamSanitize.cmake: ASan's runtime preloaded
      set_tests_properties(python.${_name} PROPERTIES
                           ENVIRONMENT_MODIFICATION "${VIRCAM_SANITIZE_PYTHON_ENVIRONMENT}")
    endif()
  endforeach()
endif()

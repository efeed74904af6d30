# ctest package.install_and_use: cmake --install the build tree into a fresh temporary prefix,
# configure and build tests/package against it (nothing of the source or build tree on its
# include path), and run it.
# Also runs the installed command line, and imports the installed Python module when PYTHON is given.
#   cmake -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=... [-DPYTHON=/usr/bin/python3] -P run.cmake
foreach(v BUILD_DIR SOURCE_DIR WORK_DIR)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "run.cmake needs -D${v}=...")
  endif()
endforeach()
file(REMOVE_RECURSE ${WORK_DIR})
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
endfunction()
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix)
run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/package -B ${WORK_DIR}/build -G Ninja -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCMAKE_FIND_PACKAGE_PREFER_CONFIG=ON)
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build)
execute_process(COMMAND ${WORK_DIR}/build/package_test RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "package_test failed (${rc})")
endif()
if(EXISTS ${WORK_DIR}/prefix/bin/vircam)
  run(${WORK_DIR}/prefix/bin/vircam cameras fisheye3)
endif()
if(PYTHON)
  file(GLOB_RECURSE _module ${WORK_DIR}/prefix/*/vircam.*.so)
  if(NOT _module)
    message(FATAL_ERROR "the Python module was not installed under ${WORK_DIR}/prefix")
  endif()
  get_filename_component(_dir ${_module} DIRECTORY)
  run(${CMAKE_COMMAND} -E env PYTHONPATH=${_dir} PYTHONDONTWRITEBYTECODE=1 ${PYTHON} -c
      "import vircam, numpy; out, mask = vircam.remap(numpy.zeros((8, 16, 3), numpy.uint8), 'equirect:4x2'); assert out.shape == (2, 4, 3) and mask.all()")
endif()
file(REMOVE_RECURSE ${WORK_DIR})

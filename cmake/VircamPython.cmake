# VIRCAM_WITH_PYTHON: the Python module `vircam` (tools/python, pybind11), for Debian's
# /usr/bin/python3 (the python3 first on PATH may be another one, without Debian's numpy).
# On by default when vircam is the top-level project and pybind11 (pybind11-dev) and the Python
# headers (python3-dev) are found; asking for it explicitly makes their absence an error.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the vircam module is built for")
endif()
set(PYBIND11_FINDPYTHON ON)
if(DEFINED VIRCAM_WITH_PYTHON AND VIRCAM_WITH_PYTHON)
  find_package(pybind11 2.10 CONFIG REQUIRED)
else()
  find_package(pybind11 2.10 CONFIG QUIET)
endif()
set(_vircam_python_default OFF)
if(_vircam_top AND pybind11_FOUND AND TARGET Python::Module)
  set(_vircam_python_default ON)
endif()
option(VIRCAM_WITH_PYTHON "Build the Python module (pybind11-dev, python3-dev)" ${_vircam_python_default})
if(VIRCAM_WITH_PYTHON)
  add_subdirectory(tools/python)
endif()

# VIRCAM_SANITIZE: build every vircam target (libraries, CLI, tests, benchmarks, the Python module)
# with the compiler's sanitizers, e.g. -DVIRCAM_SANITIZE=address,undefined. tools/sanitize.sh
# builds build-san this way and runs ctest with the runtime options and suppressions it needs
# (docs/reliability.md, Sanitizers).
#
# Unlike the other options this one is a list, not a boolean: it is passed to -fsanitize= as
# given. Empty (the default) or OFF changes nothing in the build.
#
# The flags go on each target (the style's per-target rule) but are not written into each
# CMakeLists: at the end of the top-level CMakeLists every target defined in the tree is given
# them, so a target added later is covered without anyone remembering to.
set(VIRCAM_SANITIZE "" CACHE STRING
    "Sanitizers for every vircam target, as for -fsanitize= (e.g. address,undefined); empty: none")

if(VIRCAM_SANITIZE AND NOT VIRCAM_SANITIZE STREQUAL "OFF")
  # -fno-sanitize-recover: a UBSan report aborts the process, so it fails the test that made it
  # (by default UBSan prints and goes on, and the test would pass).
  # Frame pointers: the fast unwinder gives whole stacks in reports; -g1: file:line in them.
  # -O1 (after the build type's -O3, so it wins): instrumented code at -O3 took 4.8x the CPU time of
  # a normal compile, at -O1 1.9x (engine/core/bvh.cpp, gcc 12), and -O1 is what ASan's authors
  # advise; the sanitized build is for finding bugs, not for speed.
  set(VIRCAM_SANITIZE_COMPILE_OPTIONS
      -O1 -fsanitize=${VIRCAM_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer -g1)
  # Eigen stops trusting malloc's 16-byte alignment when it sees __SANITIZE_ADDRESS__ and frees its
  # heap arrays with its own aligned_free, which reads a pointer stored before the block. Debian's
  # OpenGV, not instrumented, allocates with plain malloc the arrays vircam frees
  # (opengv::transformations_t in host/localize/pose_solver.cpp): ASan reported a heap-buffer-
  # overflow there. Telling Eigen malloc is aligned, as it assumes in the normal build, keeps the two
  # sides alike; ASan's malloc gives 16-byte alignment on x86-64, all that SSE Eigen needs (AVX is
  # kept off: host/localize/opengv_avx_guard.h).
  set(VIRCAM_SANITIZE_DEFINITIONS EIGEN_MALLOC_ALREADY_ALIGNED=1)
  set(VIRCAM_SANITIZE_LINK_OPTIONS -fsanitize=${VIRCAM_SANITIZE} -fno-sanitize-recover=all)
  message(STATUS "vircam: sanitizers ${VIRCAM_SANITIZE} on every target")

  function(_vircam_sanitize_directory dir)
    get_property(_targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
    foreach(_t IN LISTS _targets)
      get_target_property(_type ${_t} TYPE)
      if(_type MATCHES "^(EXECUTABLE|SHARED_LIBRARY|MODULE_LIBRARY|STATIC_LIBRARY|OBJECT_LIBRARY)$")
        target_compile_options(${_t} PRIVATE ${VIRCAM_SANITIZE_COMPILE_OPTIONS})
        target_compile_definitions(${_t} PRIVATE ${VIRCAM_SANITIZE_DEFINITIONS})
      endif()
      if(_type MATCHES "^(EXECUTABLE|SHARED_LIBRARY|MODULE_LIBRARY)$")
        target_link_options(${_t} PRIVATE ${VIRCAM_SANITIZE_LINK_OPTIONS})
      elseif(_type STREQUAL "STATIC_LIBRARY")
        # Whatever links an instrumented static library needs the runtime, the installed package's
        # users included (tests/package builds against it).
        target_link_options(${_t} INTERFACE ${VIRCAM_SANITIZE_LINK_OPTIONS})
      endif()
    endforeach()
    get_property(_subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
    foreach(_d IN LISTS _subdirs)
      _vircam_sanitize_directory(${_d})
    endforeach()
  endfunction()

  # The Python module is loaded by /usr/bin/python3, which is not instrumented: ASan's runtime must
  # be the first library in the process, so the python tests (tools/python/CMakeLists.txt) preload
  # it, the one of the compiler that links the module. LSan is off there: at exit it would list
  # what CPython, NumPy and PyTorch never free, none of it vircam's (the C++ tests cover vircam's
  # code with leak checking on).
  if(VIRCAM_SANITIZE MATCHES "address")
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                    OUTPUT_VARIABLE _vircam_asan OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(NOT IS_ABSOLUTE "${_vircam_asan}" OR NOT EXISTS "${_vircam_asan}")
      message(FATAL_ERROR "VIRCAM_SANITIZE: ${CMAKE_CXX_COMPILER} has no ASan runtime (libasan.so)")
    endif()
    # libstdc++ too: loaded only later, by the module, it leaves ASan's __cxa_throw interceptor
    # unresolved, and the first C++ exception aborts the process with a CHECK failure and no message.
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so.6
                    OUTPUT_VARIABLE _vircam_stdcxx OUTPUT_STRIP_TRAILING_WHITESPACE)
    set(_vircam_preload ${_vircam_asan})
    if(IS_ABSOLUTE "${_vircam_stdcxx}" AND EXISTS "${_vircam_stdcxx}")
      string(APPEND _vircam_preload ":${_vircam_stdcxx}")
    endif()
    set(VIRCAM_SANITIZE_PYTHON_ENVIRONMENT
        LD_PRELOAD=set:${_vircam_preload} ASAN_OPTIONS=string_append::detect_leaks=0)
  endif()

  cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL _vircam_sanitize_directory ${PROJECT_SOURCE_DIR})
endif()

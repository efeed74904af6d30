#pragma once
// Included first by every translation unit that includes OpenGV. Debian's libopengv is compiled
// for plain x86-64, where Eigen aligns fixed-size types to 16 bytes; code compiled with AVX
// (-march=native, -mavx) assumes 32, and Eigen objects passed across the library boundary then
// crash inside OpenGV (misaligned aligned loads). host/CMakeLists.txt adds -mno-avx to these files;
// this stops the build if a flag turned AVX back on. The ctest opengv_avx_guard checks it fires.
#if defined(__AVX__)
#error "OpenGV translation units must not be compiled with AVX (-march=native / -mavx): Debian's libopengv uses 16-byte Eigen alignment"
#endif

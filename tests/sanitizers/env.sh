# The sanitizers' run-time options, sourced by tools/sanitize.sh and tools/fuzz.sh (its sanitized
# unit tests). Exported before a build too: gtest_discover_tests runs the instrumented binaries.
# ASan: halt_on_error=1, abort_on_error=0: a report ends the process with exit 1, which fails the
#   test (a CLI run by an end-to-end test too: the test checks its exit status). detect_leaks=1:
#   LeakSanitizer checks each process at exit. check_initialization_order + strict_init_order:
#   a global initialised from another file's global that may not be ready yet is reported.
# LSan: leaks are reported except those allocated inside the libraries named in lsan.supp.
# UBSan: -fno-sanitize-recover (cmake/VircamSanitize.cmake, cmake/VircamFuzz.cmake) already aborts
#   on a report; print_stacktrace=1 says where it came from.
_vircam_supp=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=0:check_initialization_order=1:strict_init_order=1:suppressions=$_vircam_supp/asan.supp"
export LSAN_OPTIONS="suppressions=$_vircam_supp/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$_vircam_supp/ubsan.supp"
unset _vircam_supp

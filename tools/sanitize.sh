#!/usr/bin/env bash
# The test suite under AddressSanitizer (with LeakSanitizer) + UndefinedBehaviorSanitizer, lavapipe
# included: like tools/test.sh, but builds into ./build-san (or $VIRCAM_SAN_BUILD_DIR) with
# -DVIRCAM_SANITIZE=address,undefined. Extra arguments go to ctest, e.g. tools/sanitize.sh -L unit;
# $VIRCAM_SAN_TARGETS (e.g. "vircam_unit_tests vircam_e2e_tests") builds only those targets, for a
# ctest selection that needs no others (CI: .ci/run).
# Any report fails the test that made it. docs/reliability.md (Sanitizers) lists the suppressions
# in tests/sanitizers/ and why each is there.
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
VIRCAM_BUILD_DIR=${VIRCAM_SAN_BUILD_DIR:-$VIRCAM_ROOT/build-san}
VIRCAM_CMAKE_ARGS="-DVIRCAM_SANITIZE=address,undefined"
supp=$VIRCAM_ROOT/tests/sanitizers

# Exported before the build too: gtest_discover_tests runs the instrumented test binaries then.
# ASan: halt_on_error=1, abort_on_error=0: a report ends the process with exit 1, which fails the
#   test (a CLI run by an end-to-end test too: the test checks its exit status). detect_leaks=1:
#   LeakSanitizer checks each process at exit. check_initialization_order + strict_init_order:
#   a global initialised from another file's global that may not be ready yet is reported.
# LSan: leaks are reported except those allocated inside the libraries named in lsan.supp.
# UBSan: -fno-sanitize-recover (cmake/VircamSanitize.cmake) already aborts on a report;
#   print_stacktrace=1 says where it came from.
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=0:check_initialization_order=1:strict_init_order=1:suppressions=$supp/asan.supp"
export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$supp/ubsan.supp"

vircam_install_packages
vircam_build ${VIRCAM_SAN_TARGETS:-}
cd "$VIRCAM_BUILD_DIR"
ctest --output-on-failure -j "$(nproc)" "$@"

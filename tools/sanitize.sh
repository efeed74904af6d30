#!/usr/bin/env bash
# The test suite under AddressSanitizer (with LeakSanitizer) + UndefinedBehaviorSanitizer, lavapipe
# included: like tools/test.sh, but builds into ./build-san (or $VIRCAM_SAN_BUILD_DIR) with
# -DVIRCAM_SANITIZE=address,undefined. Extra arguments go to ctest, e.g. tools/sanitize.sh -L unit.
# Any report fails the test that made it. docs/reliability.md (Sanitizers) lists the suppressions
# in tests/sanitizers/ and why each is there.
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
VIRCAM_BUILD_DIR=${VIRCAM_SAN_BUILD_DIR:-$VIRCAM_ROOT/build-san}
VIRCAM_CMAKE_ARGS="-DVIRCAM_SANITIZE=address,undefined"
supp=$VIRCAM_ROOT/tests/sanitizers

# Set before the build too: gtest_discover_tests runs the instrumented test binaries while building.
# halt_on_error / abort_on_error=0: a report ends the process with a nonzero exit, which fails the
# test (also in a child: the CLI under an end-to-end test).
# detect_leaks=1: LSan runs at exit of each process; leaks inside the Vulkan driver and loader are
# suppressed by name in lsan.supp.
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=0:strict_init_order=1:check_initialization_order=1:detect_stack_use_after_return=0:suppressions=$supp/asan.supp"
export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$supp/ubsan.supp"

vircam_install_packages
vircam_build
cd "$VIRCAM_BUILD_DIR"
ctest --output-on-failure -j "$(nproc)" "$@"

#!/usr/bin/env bash
# The test suite under AddressSanitizer (with LeakSanitizer) + UndefinedBehaviorSanitizer, lavapipe
# included: like tools/test.sh, but builds into ./build-san (or $VIRCAM_SAN_BUILD_DIR) with
# -DVIRCAM_SANITIZE=address,undefined. Extra arguments go to ctest, e.g. tools/sanitize.sh -L unit;
# $VIRCAM_SAN_TARGETS (e.g. "vircam_unit_tests vircam_e2e_tests") builds only those targets, for a
# ctest selection that needs no others.
# Any report fails the test that made it. docs/reliability.md (Sanitizers) lists the suppressions
# in tests/sanitizers/ and why each is there.
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
VIRCAM_BUILD_DIR=${VIRCAM_SAN_BUILD_DIR:-$VIRCAM_ROOT/build-san}
VIRCAM_CMAKE_ARGS="-DVIRCAM_SANITIZE=address,undefined"

source "$VIRCAM_ROOT/tests/sanitizers/env.sh"  # ASAN_OPTIONS, LSAN_OPTIONS, UBSAN_OPTIONS and why

vircam_install_packages
vircam_build ${VIRCAM_SAN_TARGETS:-}
cd "$VIRCAM_BUILD_DIR"
ctest --output-on-failure -j "$(nproc)" "$@"

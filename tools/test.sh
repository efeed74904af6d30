#!/usr/bin/env bash
# The whole test suite on a fresh Debian 12 machine: installs what is missing, builds, runs ctest
# (unit, GPU on the Vulkan device found — lavapipe without a GPU — with validation on, and CLI
# end-to-end tests). Extra arguments go to ctest, e.g. tools/test.sh -L gpu.
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
vircam_install_packages
vircam_build
cd "$VIRCAM_BUILD_DIR"
ctest --output-on-failure -j "$(nproc)" "$@"

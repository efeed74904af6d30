#!/usr/bin/env bash
# The demo on a fresh Debian 12 machine: installs what is missing, builds vircam, and remaps the
# panorama in assets/panoramas into the 360Loc paper's five cameras, with a contact sheet.
# Usage: tools/demo.sh [OUTPUT_DIR]   (default: ./demo_out)
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
vircam_install_packages
vircam_build vircam
"$VIRCAM_BUILD_DIR/tools/vircam" demo --out "${1:-demo_out}"

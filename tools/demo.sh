#!/usr/bin/env bash
# The demo on a fresh Debian 12 machine: installs what is missing, builds vircam, synthesises a
# small 360Loc-style dataset (vircam synth), writes a contact sheet, localizes the queries and
# prints the paper's metrics table (vircam demo; docs/cli.md).
# Usage: tools/demo.sh [OUTPUT_DIR]   (default: ./demo_out)
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
vircam_install_packages
vircam_build vircam
"$VIRCAM_BUILD_DIR/tools/vircam" demo --out "${1:-demo_out}"

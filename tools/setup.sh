# Sourced by tools/demo.sh and tools/test.sh: installs the Debian 12 packages vircam needs (only
# those missing) and configures + builds the tree in ./build (or $VIRCAM_BUILD_DIR).
set -euo pipefail

VIRCAM_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
VIRCAM_BUILD_DIR=${VIRCAM_BUILD_DIR:-$VIRCAM_ROOT/build}

VIRCAM_PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers glslang-tools
  libeigen3-dev libopenimageio-dev openimageio-tools libopenexr-dev
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev libopencv-dev
  pybind11-dev python3-dev python3-numpy python3-pytest python3-torch python3-torchvision
  libopengv-dev libhdf5-dev python3-h5py
  libtinygltf-dev libstb-dev libassimp-dev libembree-dev ffmpeg
  libopen3d-dev
  clang-14 libclang-rt-14-dev
  slurm-wlm munge
)

vircam_install_packages() {
  local missing=()
  for p in "${VIRCAM_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if ((${#missing[@]})); then
    echo "vircam: installing ${missing[*]}"
    local sudo=""
    [ "$(id -u)" -eq 0 ] || sudo=sudo
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  fi
}

# vircam_build [targets...]; $VIRCAM_CMAKE_ARGS: more configure options (tools/sanitize.sh sets them)
vircam_build() {
  cmake -S "$VIRCAM_ROOT" -B "$VIRCAM_BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release ${VIRCAM_CMAKE_ARGS:-} >/dev/null
  if (($#)); then
    cmake --build "$VIRCAM_BUILD_DIR" -j "$(nproc)" --target "$@"
  else
    cmake --build "$VIRCAM_BUILD_DIR" -j "$(nproc)"
  fi
}

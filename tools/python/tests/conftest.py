# Shared by the Python tests: the paths ctest passes in the environment (tools/python/CMakeLists.txt).
import os
import pathlib
import subprocess

import numpy as np
import pytest


def camera_grid_binary():
    return os.environ.get("VIRCAM_CAMERA_GRID")


def vircam_binary():
    return os.environ.get("VIRCAM_BINARY")


@pytest.fixture
def cli():
    """Runs the `vircam` command line; returns the CompletedProcess (text)."""
    binary = vircam_binary()
    if not binary:
        pytest.skip("VIRCAM_BINARY is not set (built without VIRCAM_BUILD_TOOLS)")

    def run(*args, check=True):
        r = subprocess.run([binary, *map(str, args)], capture_output=True, text=True)
        if check and r.returncode != 0:
            raise AssertionError(f"vircam {' '.join(map(str, args))} exited {r.returncode}: {r.stderr}")
        return r

    return run


def random_image(shape, dtype, seed):
    """Fixed-seed pixels: uint8 / uint16 over their whole range, float32 in [-1, 2]."""
    rng = np.random.default_rng(seed)
    if np.issubdtype(dtype, np.integer):
        return rng.integers(0, np.iinfo(dtype).max + 1, size=shape, dtype=dtype)
    return rng.uniform(-1, 2, size=shape).astype(dtype)

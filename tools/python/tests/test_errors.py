# Bad arguments raise Python exceptions with clear messages (the command line's, where it has
# one) and leave the interpreter working; nothing is converted silently.
import subprocess
import sys

import numpy as np
import pytest

import vircam

PANO = np.zeros((16, 32, 3), np.uint8)
PIN = vircam.Camera.from_params("pinhole", 8, 6, dict(fx=5, fy=5, cx=4, cy=3))


@pytest.mark.parametrize("image,error,match", [
    (PANO.astype(np.float64), TypeError, "dtype float64: use uint8, uint16 or float32"),
    (PANO.astype(np.int32), TypeError, "dtype int32"),
    (PANO.astype(">u2"), TypeError, "dtype >u2"),
    (PANO.tolist(), TypeError, "must be a NumPy array"),
    (np.zeros(32, np.uint8), ValueError, r"shape \(32,\): expected HxW"),
    (np.zeros((1, 2, 16, 32, 3), np.uint8), ValueError, "expected HxW"),
    (np.zeros((16, 32, 5), np.uint8), ValueError, "1 to 4 channels"),
    (np.zeros((16, 0, 3), np.uint8), ValueError, "positive size"),
])
def test_bad_images(image, error, match):
    with pytest.raises(error, match=match):
        vircam.remap(image, PIN)


def test_bad_cameras(tmp_path):
    with pytest.raises(ValueError, match=r"alpha must be in \[0, 1\] \(alpha=1.5"):
        vircam.Camera.from_params("double_sphere", 64, 64, dict(fx=20, fy=20, cx=32, cy=32, xi=0, alpha=1.5))
    with pytest.raises(ValueError, match="fx"):
        vircam.Camera.from_params("pinhole", 64, 64, dict(fx=-20, fy=20, cx=32, cy=32))
    with pytest.raises(ValueError, match="missing|fx"):
        vircam.Camera.from_params("pinhole", 64, 64, dict(fy=20, cx=32, cy=32))
    # A key the model does not have (a camera file ignores it; from_params says so).
    with pytest.raises(ValueError, match=r"unknown key 'xi' for a pinhole camera \(its keys: fx, fy, cx, cy\)"):
        vircam.Camera.from_params("pinhole", 64, 64, dict(fx=20, fy=20, cx=32, cy=32, xi=0.1))
    with pytest.raises(ValueError, match="unknown camera model 'fisheye'"):
        vircam.Camera.from_params("fisheye", 64, 64, dict())
    with pytest.raises(ValueError, match="unknown camera preset 'fisheye9'.*fisheye3"):
        vircam.Camera.preset("fisheye9")
    with pytest.raises(RuntimeError, match="unknown camera 'nope': not a preset"):
        vircam.remap(PANO, "nope")
    bad = tmp_path / "bad.yaml"
    bad.write_text("model: double_sphere\nimgw: 64\nimgh: 64\nfx: 20\nfy: 20\ncx: 32\ncy: 32\nxi: 3\nalpha: 0.5\n")
    with pytest.raises(RuntimeError, match=r"bad.yaml: double_sphere camera: xi must be in \[-1, 1\]"):
        vircam.remap(PANO, str(bad))
    with pytest.raises(RuntimeError, match="bad.yaml"):
        vircam.Camera.from_file(bad)
    with pytest.raises(TypeError, match="vircam.Camera or a camera spec"):
        vircam.remap(PANO, 42)


def test_bad_remap_arguments():
    with pytest.raises(ValueError, match="image is 32x16 but camera from_ is pinhole 8x6"):
        vircam.remap(PANO, "equirect:32x16", from_=PIN)
    with pytest.raises(ValueError, match="at most one of rotation, rotate and quat"):
        vircam.remap(PANO, PIN, rotate=(0, 0, 0), quat=(1, 0, 0, 0))
    with pytest.raises(ValueError, match=r"rotate must have shape \(\.\.\., 3\)"):
        vircam.remap(PANO, PIN, rotate=(1, 2))
    with pytest.raises(ValueError, match="not a rotation matrix"):
        vircam.remap(PANO, PIN, rotation=np.diag([1.0, 1.0, 2.0]))
    with pytest.raises(ValueError, match="not a rotation matrix"):
        vircam.remap(PANO, PIN, rotation=np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ValueError, match="quaternion"):
        vircam.remap(PANO, PIN, quat=(0, 0, 0, 0))
    with pytest.raises(ValueError, match="interp 'cubic': use nearest, bilinear, bicubic, aa or lanczos3"):
        vircam.remap(PANO, PIN, interp="cubic")
    with pytest.raises(TypeError):
        vircam.remap(PANO, PIN, (0, 0, 0))  # options are keyword-only
    out, _ = vircam.remap(PANO, PIN)  # and the module still works afterwards
    assert out.shape == (6, 8, 3)


def test_bad_files(tmp_path):
    with pytest.raises(RuntimeError, match="missing.png: cannot read image"):
        vircam.read_image(tmp_path / "missing.png")
    (tmp_path / "trunc.png").write_bytes(b"\x89PNG\r\n\x1a\n garbage")
    with pytest.raises(RuntimeError, match="trunc.png: cannot read image"):
        vircam.read_image(tmp_path / "trunc.png")
    with pytest.raises(RuntimeError, match="out.jpg"):
        vircam.write_image(tmp_path / "out.jpg", np.zeros((4, 4, 3), np.uint16))
    assert not (tmp_path / "out.jpg").exists()
    with pytest.raises(RuntimeError, match="poses.txt:1: expected 8 fields"):
        (tmp_path / "poses.txt").write_text("a.jpg 1 2 3\n")
        vircam.read_poses(tmp_path / "poses.txt", "360loc-txt")
    with pytest.raises(ValueError, match="hloc"):
        vircam.read_poses(tmp_path / "poses.txt", "colmap")


def test_an_unknown_device_is_an_error_listing_the_devices():
    with pytest.raises(RuntimeError, match="llvmpipe"):
        vircam.Gpu(device="no-such-gpu")


def test_errors_never_crash_the_interpreter():
    # The same bad calls in a fresh interpreter: it must exit normally (a crash gives a signal).
    code = ("import numpy as np, vircam\n"
            "for bad in (np.zeros((4, 4), np.float64), np.zeros(3, np.uint8), None):\n"
            "    try: vircam.remap(bad, 'pinhole')\n"
            "    except (TypeError, ValueError) as e: print(type(e).__name__)\n"
            "print('ok')\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["TypeError", "ValueError", "TypeError", "ok"]

# The VC2 loader of the APR workflow (examples/apr/vc2.py, docs/apr.md): each view's label agrees
# with its rendered pixels (a painted world point is where the label projects it), batches are
# deterministic under a seed, and the precomputed set is the same batches.
import json
import os
import sys

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="python3-torch is not installed (tools/setup.sh installs it)")
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vircam  # noqa: E402
from vc2 import Frames, PrecomputedViews, VC2Views, precompute  # noqa: E402

torch.set_num_threads(1)
W, H = 256, 128


def world_from_cam(i):
    m = np.eye(4)
    m[:3, :3] = vircam.rotation_from_yaw_pitch_roll(70 * i + 10, 4 * i - 3, 2 * i)
    m[:3, 3] = [1.5 * i - 2, -1.6, 0.7 * i]
    return m


MARKER = np.array([0.4, -1.9, 2.2])  # a world point every reference sees, painted white on black


def marker_scene(root, n=3, radius=2.5):
    """n references (black panoramas, one white disc where the world point MARKER is)."""
    seq = root / "mapping" / "daytime_360_0"
    (seq / "image").mkdir(parents=True)
    eq = vircam.Camera.equirect(W, H)
    poses = {}
    for i in range(n):
        cam_from_world = np.linalg.inv(world_from_cam(i))
        (u, v), ok = eq.project(cam_from_world[:3, :3] @ MARKER + cam_from_world[:3, 3])
        assert ok
        cols, rows = np.meshgrid(np.arange(W) + 0.5, np.arange(H) + 0.5)
        du = (cols - u + W / 2) % W - W / 2  # across the seam
        pano = np.zeros((H, W, 3), np.uint8)
        pano[du**2 + (rows - v) ** 2 <= radius**2] = 255
        vircam.write_image(seq / "image" / f"{i:04d}.png", pano)
        poses[f"{i:04d}.png"] = world_from_cam(i).tolist()
    (seq / "camera_pose.json").write_text(json.dumps(poses))
    return root


def test_view_labels_project_the_marker_where_the_view_shows_it(tmp_path):
    frames = Frames(marker_scene(tmp_path), pano_width=W)
    views = VC2Views(frames, size=64, frames_per_batch=3, views_per_camera=2, interp="bilinear", seed=3)
    seen = empty = 0
    for step in range(4):
        b = views.batch(step)
        for i in range(len(b["camera"])):
            cam = views.cameras[views.camera_names.index(b["camera"][i])]
            v_from_world = b["cam_from_world"][i].numpy()
            # the label's centre is the reference's centre
            f = int(b["frame"][i])
            np.testing.assert_allclose(-v_from_world[:3, :3].T @ v_from_world[:3, 3], frames.centers[f], atol=1e-9)
            (px, py), ok = cam.project(v_from_world[:3, :3] @ MARKER + v_from_world[:3, 3])
            img = b["images"][i, 0].numpy()
            if ok and 6 < px < 58 and 6 < py < 58:
                ys, xs = np.nonzero(img > 0.05)
                assert len(xs), f"view {i} of step {step}: the marker should be at {px:.1f}, {py:.1f}"
                w = img[ys, xs]
                cx, cy = (w * (xs + 0.5)).sum() / w.sum(), (w * (ys + 0.5)).sum() / w.sum()
                # a 5 px disc on the panorama, about 5 px in the view: its centre within 1 px
                assert np.hypot(cx - px, cy - py) < 1.0, (b["camera"][i], px, py, cx, cy)
                seen += 1
            elif not ok or not (-6 < px < 70 and -6 < py < 70):
                assert img.max() < 0.05  # the label says the view does not look at it: nothing drawn
                empty += 1
    assert seen >= 10 and empty >= 10, (seen, empty)


def test_batches_are_deterministic_and_precomputed_is_the_same(tmp_path):
    root = marker_scene(tmp_path / "scene")
    a = VC2Views(Frames(root, pano_width=W), size=32, frames_per_batch=2, seed=7)
    b = VC2Views(Frames(root, pano_width=W), size=32, frames_per_batch=2, seed=7)
    c = VC2Views(Frames(root, pano_width=W), size=32, frames_per_batch=2, seed=8)
    for step in (0, 5):
        x, y = a.batch(step), b.batch(step)
        assert x["images"].shape == (8, 3, 32, 32)
        assert torch.equal(x["images"], y["images"]) and torch.equal(x["cam_from_world"], y["cam_from_world"])
        assert not torch.equal(x["cam_from_world"], c.batch(step)["cam_from_world"])
    assert not torch.equal(a.batch(0)["cam_from_world"], a.batch(1)["cam_from_world"])
    pre = PrecomputedViews(precompute(a, tmp_path / "pre", 2))
    for step in range(2):
        x, p = a.batch(step), pre.batch(step)
        assert torch.equal(x["cam_from_world"], p["cam_from_world"]) and x["camera"] == p["camera"]
        assert (x["images"] - p["images"]).abs().mean() < 0.02  # JPEG at quality 95

# The VC2 augmentation example (examples/vc2_dataset.py) for a few batches through a DataLoader:
# shapes, determinism by seed and epoch, and poses that agree with the pixels (each view's pixel
# equals the panorama's pixel in the direction its pose says it looks).
import json
import os
import sys

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="python3-torch is not installed (tools/setup.sh installs it)")
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vircam  # noqa: E402
from vc2_dataset import VirtualCameraViews  # noqa: E402


def tiny_scene(root, n=3):
    rng = np.random.default_rng(0)
    seq = root / "mapping" / "daytime_360_0"
    (seq / "image").mkdir(parents=True)
    poses = {}
    for i in range(n):
        vircam.write_image(seq / "image" / f"{i:04d}.png", rng.integers(0, 256, (32, 64, 3), dtype=np.uint8))
        world_from_cam = np.eye(4)
        world_from_cam[:3, :3] = vircam.rotation_from_yaw_pitch_roll(40 * i, 5 * i, 0)
        world_from_cam[:3, 3] = [i, 0.5, -i]
        poses[f"{i:04d}.png"] = world_from_cam.tolist()
    (seq / "camera_pose.json").write_text(json.dumps(poses))
    return root


def make(root, **kw):
    pin = vircam.Camera.from_params("pinhole", 24, 20, dict(fx=14, fy=14, cx=12, cy=10))
    fish = vircam.Camera.from_params("double_sphere", 24, 20, dict(fx=6, fy=6, cx=12, cy=10, xi=-0.18, alpha=0.59), fov=195)
    return VirtualCameraViews.from_loc360(root, cameras=[pin, fish], views_per_frame=3, interp="nearest", **kw)


def test_batches_shapes_and_determinism(tmp_path):
    data = make(tiny_scene(tmp_path))
    assert len(data) == 3
    loader = torch.utils.data.DataLoader(data, batch_size=2, shuffle=False, num_workers=0)
    batches = list(loader)
    assert [b["images"].shape for b in batches] == [(2, 3, 3, 20, 24), (1, 3, 3, 20, 24)]
    b = batches[0]
    assert b["images"].dtype == torch.float32 and 0 <= b["images"].min() and b["images"].max() <= 1
    assert b["masks"].shape == (2, 3, 20, 24) and b["masks"].dtype == torch.bool
    assert b["cam_from_world"].shape == (2, 3, 4, 4)
    assert {name for views in b["camera"] for name in views} <= {"pinhole", "double_sphere"}
    # same seed and epoch: the same bits; another epoch or seed: other views
    again = next(iter(torch.utils.data.DataLoader(make(tmp_path), batch_size=2)))
    assert torch.equal(again["images"], b["images"]) and torch.equal(again["cam_from_world"], b["cam_from_world"])
    data.set_epoch(1)
    other = next(iter(torch.utils.data.DataLoader(data, batch_size=2)))
    assert not torch.equal(other["cam_from_world"], b["cam_from_world"])
    assert not torch.equal(next(iter(torch.utils.data.DataLoader(make(tmp_path, seed=5), batch_size=2)))["images"], b["images"])


def test_view_poses_agree_with_the_pixels(tmp_path):
    data = make(tiny_scene(tmp_path))
    checked = matched = 0
    for index in range(len(data)):
        item = data[index]
        image_path, frame_pose = data.frames[index]
        pano = vircam.read_image(image_path)
        c_from_world = frame_pose.cam_from_world()[:3, :3]
        eq = vircam.Camera.equirect(pano.shape[1], pano.shape[0])
        # the centre of a view is shared with its frame
        for v in range(3):
            v_from_world = item["cam_from_world"][v].numpy()
            np.testing.assert_allclose(-v_from_world[:3, :3].T @ v_from_world[:3, 3], frame_pose.center_in_world, atol=1e-9)
            cam = next(c for c in data.cameras if c.model == item["camera"][v])
            u, w = np.meshgrid(np.arange(cam.width) + 0.5, np.arange(cam.height) + 0.5)
            rays, ok = cam.unproject(np.stack([u, w], -1))
            d_world = rays @ v_from_world[:3, :3]          # world_from_v * d  (row vectors)
            d_frame = d_world @ c_from_world.T              # c_from_world * d
            px = np.nan_to_num(eq.project(d_frame)[0])  # rays the view does not see are masked below
            col = np.floor(px[..., 0]).astype(int) % pano.shape[1]
            row = np.clip(np.floor(px[..., 1]).astype(int), 0, pano.shape[0] - 1)
            expect = pano[row, col] / 255.0
            got = item["images"][v].permute(1, 2, 0).numpy()
            valid = ok & item["masks"][v].numpy()
            checked += valid.sum()
            matched += (np.abs(got - expect).max(-1) < 1e-6)[valid].sum()
    assert checked > 500
    assert matched >= 0.99 * checked  # nearest-pixel ties may round either way

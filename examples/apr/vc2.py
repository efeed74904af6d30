"""Training data for absolute pose regression on a 360Loc scene (docs/apr.md).

- `Frames`: a scene's 360-degree references (every mapping sequence) with their poses, decoded
  once and kept in memory at a working size.
- `VC2Views`: virtual views cut from them on the fly (360Loc's VC2): each batch picks reference
  frames and random rotations and renders, per camera, every frame x rotation in one GPU
  submission through vircam.Remapper. Labels are exact: a view v cut from frame c with
  c_from_v = the remap's input_from_output shares c's centre, and
  v_from_world = c_from_v^T * c_from_world (docs/conventions.md). Nothing is written.
- `precompute` / `PrecomputedViews`: the same batches written to JPEG files and read back
  (training set (c), and the loader benchmark's baseline).

A batch is a dict: "images" float32 (N, 3, S, S) in [0, 1], "cam_from_world" float64 (N, 4, 4),
"camera" (N names), "frame" (N reference indices). Batch `step` of a given seed is the same bits
on every run (numpy's generator seeded by (seed, step); the remap is deterministic).
"""
import json
import os
import sys
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
import vircam  # noqa: E402
from vc2_dataset import scaled_camera  # noqa: E402

# The paper's virtual cameras (360Loc Table 2; vircam's presets): pinhole 85 deg, Double Sphere
# 120 / 150 / 195 deg.
VC2_CAMERAS = ("pinhole", "fisheye1", "fisheye2", "fisheye3")


def to_tensor(images):
    """(N, H, W, C) uint8 / uint16 / float32 -> float32 (N, 3, H, W) in [0, 1] (grey is repeated)."""
    scale = {np.dtype(np.uint8): 255.0, np.dtype(np.uint16): 65535.0}.get(images.dtype, 1.0)
    t = torch.from_numpy(np.ascontiguousarray(images)).float().div_(scale)
    if t.ndim == 3:
        t = t[..., None]
    t = t.permute(0, 3, 1, 2)
    return t[:, :3] if t.shape[1] >= 3 else t.expand(-1, 3, -1, -1)


def resize(images, size):
    """Every image (any camera, any aspect) to size x size, antialiased: the network's input."""
    return F.interpolate(images, size=(size, size), mode="bilinear", align_corners=False, antialias=True)


def scene_camera(scene_root, name):
    """The scene's own camera_config/<name>.yaml where it has one (its field of view), else the preset."""
    path = Path(scene_root) / "camera_config" / f"{name}.yaml"
    return vircam.Camera(str(path)) if path.exists() else vircam.Camera(name)


class Frames:
    """The 360-degree references of a scene with their poses, in memory at pano_width x pano_width/2."""

    def __init__(self, scene_root, pano_width=256, gpu_device=""):
        scene = vircam.open_loc360_scene(str(scene_root))
        self.root = Path(scene_root)
        self.names, self.poses, panos = [], [], []
        self.remapper = vircam.Remapper(vircam.Gpu(gpu_device))
        target = f"equirect:{pano_width}x{pano_width // 2}"
        for seq in scene.find("mapping"):
            if seq.camera_pose_json is None:
                continue
            poses = vircam.read_poses(seq.camera_pose_json, "360loc-json")
            for name in seq.images:
                if name not in poses:
                    continue
                pano = vircam.read_image(seq.image_dir / name)
                if pano.shape[1] != pano_width:  # antialiased, on the device
                    pano, _ = self.remapper.run(pano, target, interp="aa", mask=False)
                if pano.ndim == 2:
                    pano = pano[..., None]
                panos.append(pano[..., :3] if pano.shape[2] >= 3 else np.repeat(pano, 3, axis=2))
                self.names.append(f"{seq.group}/{seq.name}/image/{name}")
                self.poses.append(poses[name].cam_from_world())
        if not panos:
            raise ValueError(f"{scene_root}: no mapping images with poses")
        self.panos = np.ascontiguousarray(np.stack(panos))  # (F, H, W, 3)
        # On the device once: each batch's views are cut from these, and the "aa" filter's mip
        # pyramid of each is built once, not once per batch and camera.
        self.resident = [self.remapper.upload(p) for p in self.panos]
        self.poses = np.stack(self.poses)  # (F, 4, 4) cam_from_world
        self.centers = np.array([-p[:3, :3].T @ p[:3, 3] for p in self.poses])

    def __len__(self):
        return len(self.names)

    def references(self, indices, size):
        """The 360-degree references themselves as network input (training set (a))."""
        return {
            "images": resize(to_tensor(self.panos[indices]), size),
            "cam_from_world": torch.from_numpy(self.poses[indices]),
            "camera": ["360"] * len(indices),
            "frame": torch.as_tensor(np.asarray(indices)),
        }


def random_rotations(rng, n, yaw_deg, pitch_deg, roll_deg):
    """n orientations c_from_v = Ry(yaw) Rx(pitch) Rz(roll), each angle uniform in its range."""
    ypr = rng.uniform([yaw_deg[0], pitch_deg[0], roll_deg[0]], [yaw_deg[1], pitch_deg[1], roll_deg[1]], size=(n, 3))
    return np.stack([vircam.rotation_from_yaw_pitch_roll(*a) for a in ypr])


class VC2Views:
    """Random virtual views of `frames`, rendered on the device, with exact labels.

    Batch `step`: `frames_per_batch` reference frames (drawn with the (seed, step) generator), and for
    each camera `views_per_camera` orientations; every frame x orientation of a camera is one remap
    submission. So a batch holds frames_per_batch x len(cameras) x views_per_camera views.
    The orientation ranges default to those of vircam's query crops (yaw uniform, pitch +-10 deg,
    roll +-5 deg: host/views/query_sampling.h), so views look like the queries.
    """

    def __init__(self, frames, size=64, cameras=VC2_CAMERAS, frames_per_batch=8, views_per_camera=1,
                 yaw_deg=(-180, 180), pitch_deg=(-10, 10), roll_deg=(-5, 5), interp="aa", seed=0, resident=True):
        self.frames = frames
        self.size = size
        self.camera_names = list(cameras)
        self.cameras = [scaled_camera(scene_camera(frames.root, c), size, size) for c in cameras]
        self.frames_per_batch = frames_per_batch
        self.views_per_camera = views_per_camera
        self.ranges = (yaw_deg, pitch_deg, roll_deg)
        self.interp = interp
        self.seed = seed
        self.resident = resident  # False: upload the batch's references with every submission (the same bytes)

    def plan(self, step):
        """(frame indices, per camera the c_from_v stack) of batch `step`: a pure function of (seed, step)."""
        rng = np.random.default_rng([self.seed, step])
        idx = rng.choice(len(self.frames), size=min(self.frames_per_batch, len(self.frames)), replace=False)
        rots = [random_rotations(rng, self.views_per_camera, *self.ranges) for _ in self.cameras]
        return np.sort(idx), rots

    def batch(self, step):
        idx, rots = self.plan(step)
        panos = [self.frames.resident[i] for i in idx] if self.resident else self.frames.panos[idx]
        images, poses, names, frame = [], [], [], []
        for cam, name, c_from_v in zip(self.cameras, self.camera_names, rots):
            # (B, K, S, S, 3): all frames x orientations of this camera in one submission
            out, _ = self.frames.remapper.run(panos, cam, rotation=c_from_v, interp=self.interp, mask=False)
            out = out.reshape(len(idx), len(c_from_v), *out.shape[-3:])
            for b, f in enumerate(idx):
                for k, r in enumerate(c_from_v):
                    images.append(out[b, k])
                    v_from_world = np.eye(4)
                    v_from_world[:3, :] = r.T @ self.frames.poses[f][:3, :]
                    poses.append(v_from_world)
                    names.append(name)
                    frame.append(f)
        return {
            "images": to_tensor(np.stack(images)),
            "cam_from_world": torch.from_numpy(np.stack(poses)),
            "camera": names,
            "frame": torch.as_tensor(frame),
        }


def _write_json(path, data):
    tmp = path.with_name(f".{path.name}.tmp.{os.getpid()}")
    tmp.write_text(json.dumps(data))
    os.replace(tmp, path)


def precompute(views, out_dir, steps, quality=95):
    """Batches 0..steps-1 of `views` written to out_dir (training set (c)): JPEGs and labels.json.

    Every file is written atomically; labels.json, written last, lists each batch's files and poses.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    batches = []
    for step in range(steps):
        b = views.batch(step)
        imgs = (b["images"].permute(0, 2, 3, 1).numpy() * 255.0 + 0.5).astype(np.uint8)
        files = []
        for i, img in enumerate(imgs):
            name = f"{step:06d}_{i:03d}_{b['camera'][i]}.jpg"
            vircam.write_image(out / name, np.ascontiguousarray(img), quality)
            files.append(name)
        batches.append({"files": files, "camera": b["camera"], "frame": b["frame"].tolist(),
                        "cam_from_world": b["cam_from_world"].numpy().tolist()})
    _write_json(out / "labels.json", {"size": views.size, "seed": views.seed, "batches": batches})
    return out


class PrecomputedViews:
    """Reads the batches `precompute` wrote (decoding the JPEGs every time, as a file loader does)."""

    def __init__(self, out_dir):
        self.dir = Path(out_dir)
        meta = json.loads((self.dir / "labels.json").read_text())
        self.size = meta["size"]
        self.batches = meta["batches"]

    def __len__(self):
        return len(self.batches)

    def batch(self, step):
        b = self.batches[step % len(self.batches)]
        images = np.stack([vircam.read_image(self.dir / f) for f in b["files"]])
        return {
            "images": to_tensor(images),
            "cam_from_world": torch.tensor(b["cam_from_world"], dtype=torch.float64),
            "camera": list(b["camera"]),
            "frame": torch.as_tensor(b["frame"]),
        }

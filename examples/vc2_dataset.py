"""VC2 augmentation for absolute pose regression (360Loc's APR^vc2), on the fly with vircam.

A PyTorch Dataset over reference 360-degree frames with known poses: each item is one frame seen
by random virtual cameras (pinhole and fisheye), rendered on the GPU by vircam.remap, with each
view's pose. A view v cut from frame c shares c's centre; with input_from_output = c_from_v (the
rotation given to the remap), v_from_world = c_from_v^T * c_from_world (docs/conventions.md).

    from vc2_dataset import VirtualCameraViews
    data = VirtualCameraViews.from_loc360("atrium", cameras=["pinhole", "fisheye2"], size=(256, 256))
    loader = torch.utils.data.DataLoader(data, batch_size=8, shuffle=True)
    for epoch in range(10):
        data.set_epoch(epoch)          # new random views every epoch, the same for the same seed
        for batch in loader:
            batch["images"]            # float32 (B, V, C, H, W) in [0, 1]
            batch["masks"]             # bool (B, V, H, W): where the panorama sees the view's ray
            batch["cam_from_world"]    # float64 (B, V, 4, 4): each view's pose
            batch["camera"]            # the camera names, V lists of B

Each worker of a DataLoader makes its own vircam.Remapper (and Vulkan device) on first use, so
num_workers > 0 works with the default fork start method as long as the parent process has not
used this dataset's remapper.
"""
import numpy as np
import torch

import vircam


def scaled_camera(camera, width, height):
    """The same lens on a width x height image: focal lengths and centre scaled per axis."""
    if camera.model == "equirect":
        return vircam.Camera.equirect(width, height)
    sx, sy = width / camera.width, height / camera.height
    params = dict(camera.params)
    for key, s in (("fx", sx), ("cx", sx), ("fy", sy), ("cy", sy)):
        params[key] *= s
    return vircam.Camera.from_params(camera.model, width, height, params, fov=camera.fov_limit_deg)


class VirtualCameraViews(torch.utils.data.Dataset):
    """Random virtual views of 360-degree frames, with their poses.

    frames: a list of (image, pose): image a path or an HxWxC array (an equirect panorama), pose a
        vircam.Pose (cam_from_world of the 360 camera).
    cameras: vircam.Camera objects or specs ("pinhole", "fisheye1", a camera file, ...); each view
        picks one at random. With `size` (width, height) they are scaled to that size, so views of
        different cameras batch together; without it they must all have the same size.
    views_per_frame: V, the views per item.
    yaw_deg, pitch_deg, roll_deg: the ranges the view's orientation is drawn from, uniformly
        (yaw turns right, pitch up, roll clockwise; the orientation of the view in the 360 frame).
    seed: the same seed (and epoch) gives the same views, bit for bit.
    """

    def __init__(self, frames, cameras, views_per_frame=4, size=None, yaw_deg=(-180, 180),
                 pitch_deg=(-30, 30), roll_deg=(-10, 10), interp="bilinear", seed=0, gpu_device=""):
        if not frames:
            raise ValueError("no frames")
        self.frames = list(frames)
        self.cameras = []
        self.camera_names = []
        for c in cameras:
            cam = c if isinstance(c, vircam.Camera) else vircam.Camera(str(c))
            if size is not None:
                cam = scaled_camera(cam, *size)
            self.cameras.append(cam)
            self.camera_names.append(c if isinstance(c, str) else cam.model)
        if len({(c.width, c.height) for c in self.cameras}) != 1:
            raise ValueError("cameras of different sizes: give size=(width, height) to scale them")
        if views_per_frame < 1:
            raise ValueError("views_per_frame must be at least 1")
        self.views_per_frame = views_per_frame
        self.ranges = np.array([yaw_deg, pitch_deg, roll_deg], float)
        self.interp = interp
        self.seed = seed
        self.epoch = 0
        self.gpu_device = gpu_device
        self._remapper = None

    @classmethod
    def from_loc360(cls, scene_root, sequence=None, **kwargs):
        """The frames of a 360Loc scene's mapping sequence (the first, or the one named)."""
        scene = vircam.open_loc360_scene(scene_root)
        sequences = [s for s in scene.find("mapping") if sequence in (None, s.name)]
        if not sequences:
            raise ValueError(f"{scene_root}: no mapping sequence {sequence or ''}")
        seq = sequences[0]
        if seq.camera_pose_json is None:
            raise ValueError(f"{seq.dir}: no camera_pose.json")
        poses = vircam.read_poses(seq.camera_pose_json, "360loc-json")
        frames = [(seq.image_dir / name, poses[name]) for name in seq.images if name in poses]
        return cls(frames, **kwargs)

    def set_epoch(self, epoch):
        self.epoch = int(epoch)

    def __len__(self):
        return len(self.frames)

    def _views(self, index):
        """(camera index, c_from_v rotation) per view, from this item's own generator."""
        rng = np.random.default_rng([self.seed, self.epoch, index])
        cams = rng.integers(0, len(self.cameras), size=self.views_per_frame)
        ypr = rng.uniform(self.ranges[:, 0], self.ranges[:, 1], size=(self.views_per_frame, 3))
        return cams, ypr

    def __getitem__(self, index):
        if self._remapper is None:
            self._remapper = vircam.Remapper(vircam.Gpu(self.gpu_device))
        image, pose = self.frames[index]
        pano = vircam.read_image(image) if not isinstance(image, np.ndarray) else image
        cams, ypr = self._views(index)
        cam0 = self.cameras[0]
        channels = pano.shape[2] if pano.ndim == 3 else 1
        images = np.empty((self.views_per_frame, cam0.height, cam0.width, channels), pano.dtype)
        masks = np.empty((self.views_per_frame, cam0.height, cam0.width), np.uint8)
        resident = self._remapper.upload(pano)  # decoded and uploaded once for all views
        for c in np.unique(cams):  # one GPU submission per camera, all its views at once
            views = np.flatnonzero(cams == c)
            out, mask = self._remapper.run(resident, self.cameras[c], rotate=ypr[views], interp=self.interp)
            images[views] = out.reshape(len(views), cam0.height, cam0.width, channels)
            masks[views] = mask
        c_from_world = pose.cam_from_world()
        v_from_world = np.empty((self.views_per_frame, 4, 4))
        for v in range(self.views_per_frame):
            v_from_c = vircam.rotation_from_yaw_pitch_roll(*ypr[v]).T
            v_from_world[v] = np.eye(4)
            v_from_world[v, :3, :] = v_from_c @ c_from_world[:3, :]
        scale = {np.dtype(np.uint8): 255.0, np.dtype(np.uint16): 65535.0}.get(images.dtype, 1.0)
        tensor = torch.from_numpy(images).permute(0, 3, 1, 2).float().div_(scale)
        return {
            "images": tensor,
            "masks": torch.from_numpy(masks != 0),
            "cam_from_world": torch.from_numpy(v_from_world),
            "camera": [self.camera_names[c] for c in cams],
            "frame": index,
        }

# Query sampling and crops: vircam.sample_uniform is bit for bit an independent Python
# implementation of the generator (FNV-1a + SplitMix64, host/views/query_sampling.h), the rotations are
# the docs/conventions.md yaw/pitch/roll (and Shoemake's SO(3)) of its draws, and they are exactly the ones
# `vircam crop --sample` renders (its camera_pose.json); vircam.crop writes the CLI's bytes; each
# crop is vircam.remap of its frame with that rotation.
import json

import numpy as np
import pytest

import vircam

M64 = (1 << 64) - 1


def splitmix64(x):
    x = (x + 0x9E3779B97F4A7C15) & M64
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & M64
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & M64
    return x ^ (x >> 31)


def fnv1a(key):
    h = 0xCBF29CE484222325
    for c in key.encode():
        h = ((h ^ c) * 0x100000001B3) & M64
    return h


def uniform(seed, key, j, i):
    stream = splitmix64((splitmix64(seed ^ fnv1a(key)) + j) & M64)
    return (splitmix64((stream + 0x632BE59BD9B4E019 * (i + 1)) & M64) >> 11) * 2.0**-53


def ypr(yaw, pitch, roll):
    """docs/conventions.md: Ry(yaw) Rx(pitch) Rz(roll), right-handed about y (down), x (right), z (forward)."""
    y, p, r = np.radians([yaw, pitch, roll])
    ry = np.array([[np.cos(y), 0, np.sin(y)], [0, 1, 0], [-np.sin(y), 0, np.cos(y)]])
    rx = np.array([[1, 0, 0], [0, np.cos(p), -np.sin(p)], [0, np.sin(p), np.cos(p)]])
    rz = np.array([[np.cos(r), -np.sin(r), 0], [np.sin(r), np.cos(r), 0], [0, 0, 1]])
    return ry @ rx @ rz


def quat_matrix(w, x, y, z):
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


@pytest.mark.parametrize("seed,key", [(0, "pinhole/daytime_360_1/00042"), (7, "fisheye2/night_360_0/a_b"),
                                      (2**64 - 1, ""), (123456789, "x" * 300)])
def test_sample_uniform_is_fnv1a_splitmix64(seed, key):
    for j in (0, 1, 5, 2**40):
        for i in range(4):
            assert vircam.sample_uniform(seed, key, j, i) == uniform(seed, key, j, i)


def test_rotations_are_the_draws_yaw_pitch_roll_and_so3():
    key = vircam.query_sampling_key("fisheye2", "daytime_360_1", "00042")
    assert key == "fisheye2/daytime_360_1/00042"
    for j in range(5):
        u = [uniform(3, key, j, i) for i in range(3)]
        want = ypr(-180 + 360 * u[0], -20 + 40 * u[1], -5 + 10 * u[2])
        got = vircam.sample_rotation(3, key, j, pitch=(-20, 20), roll=(-5, 5))
        np.testing.assert_allclose(got, want, atol=1e-12)
        a, b = np.sqrt(1 - u[0]), np.sqrt(u[0])
        t1, t2 = 2 * np.pi * u[1], 2 * np.pi * u[2]
        np.testing.assert_allclose(vircam.sample_rotation(3, key, j, so3=True),
                                   quat_matrix(b * np.cos(t2), a * np.sin(t1), a * np.cos(t1), b * np.sin(t2)), atol=1e-12)
    many = vircam.sample_query_rotations(3, "fisheye2", "daytime_360_1", "00042", 5, pitch=(-20, 20), roll=(-5, 5))
    assert many.shape == (5, 3, 3)
    for j in range(5):
        np.testing.assert_array_equal(many[j], vircam.sample_rotation(3, key, j, pitch=(-20, 20), roll=(-5, 5)))
    with pytest.raises(ValueError, match="pitch range: min must be <= max"):
        vircam.sample_rotation(0, key, 0, pitch=(10, -10))
    with pytest.raises(ValueError, match=r"pitch range must lie within \[-90, 90\]"):
        vircam.sample_query_rotations(0, "a", "b", "c", 2, pitch=(-100, 0))


TINY = dict(fx=12.0, fy=12.0, cx=16.0, cy=12.0)


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    """A 360Loc-layout scene of two tiny 360° frames and a tiny pinhole camera file."""
    root = tmp_path_factory.mktemp("scene") / "atrium"
    seq = root / "query_360" / "daytime_360_0"
    (seq / "image").mkdir(parents=True)
    (root / "camera_config").mkdir()
    vircam.Camera.from_params("pinhole", 32, 24, TINY).save(root / "camera_config" / "tiny.yaml")
    rng = np.random.default_rng(1)
    poses = {}
    for k, name in enumerate(["f_00", "f_01"]):
        vircam.write_image(seq / "image" / f"{name}.png", rng.integers(0, 256, (32, 64, 3), dtype=np.uint8))
        w = np.eye(4)
        w[:3, :3] = ypr(40 * k + 10, 5, -3)
        w[:3, 3] = (k, 0.5, -2 * k)
        poses[f"{name}.png"] = vircam.Pose.from_world_from_cam(w)
    vircam.write_poses(seq / "camera_pose.json", poses, "360loc-json")
    return root


def test_crop_sample_equals_the_cli_and_the_sampled_rotations(tmp_path, cli, scene):
    cli("crop", scene, "--sample", 3, "--seed", 7, "--pitch", "-20,25", "--cameras", "tiny", "--ext", "png",
        "--out", tmp_path / "cli")
    summary = vircam.crop(scene, sample=3, seed=7, pitch=(-20, 25), cameras=["tiny"], ext="png", out=tmp_path / "py")
    assert summary["ok"] and summary["crops"] == {"written": 6, "skipped": 0, "failed": 0}
    files = sorted(p.relative_to(tmp_path / "cli") for p in (tmp_path / "cli").rglob("*") if p.is_file())
    assert len(files) == 6 + 3  # crops, camera_pose.json, camera_pose_hloc.txt, camera_config/tiny.yaml
    for f in files:
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    frames = vircam.read_poses(scene / "query_360" / "daytime_360_0" / "camera_pose.json", "360loc-json")
    crops = vircam.read_poses(tmp_path / "cli" / "query_tiny" / "daytime_tiny_0" / "camera_pose.json", "360loc-json")
    cam = vircam.Camera.from_params("pinhole", 32, 24, TINY)
    for frame, pose in frames.items():
        stem = frame.removesuffix(".png")
        rotations = vircam.sample_query_rotations(7, "tiny", "daytime_360_0", stem, 3, pitch=(-20, 25))
        image = vircam.read_image(scene / "query_360" / "daytime_360_0" / "image" / frame)
        for j in range(3):
            crop = crops[f"{stem}_{j}.png"]
            # frame_from_crop = R_frame_from_world R_crop_from_world^T; the crop keeps the frame's centre
            np.testing.assert_allclose(pose.rotation_matrix @ crop.rotation_matrix.T, rotations[j], atol=1e-9)
            np.testing.assert_allclose(crop.center_in_world, pose.center_in_world, atol=1e-9)
            out, _ = vircam.remap(image, cam, rotation=rotations[j])
            written = vircam.read_image(tmp_path / "cli" / "query_tiny" / "daytime_tiny_0" / "image" / f"{stem}_{j}.png")
            assert out.tobytes() == written.tobytes()
    again = vircam.crop(scene, sample=3, seed=7, pitch=(-20, 25), cameras=["tiny"], ext="png", out=tmp_path / "py")
    assert again["crops"] == {"written": 0, "skipped": 6, "failed": 0}  # resumes


def test_crop_errors(scene, tmp_path):
    with pytest.raises(ValueError, match="out, so3 and images go with sample"):
        vircam.crop(scene, out=tmp_path)
    with pytest.raises(ValueError, match="shard"):
        vircam.crop(scene, sample=1, out=tmp_path, shard="3/2")
    with pytest.raises(ValueError, match="interp 'fancy'"):
        vircam.crop(scene, interp="fancy")
    with pytest.raises(ValueError, match="nope"):
        vircam.crop(scene, sample=1, out=tmp_path / "o", cameras=["nope"])

# vircam.depth / RaycastScene on NumPy: bit for bit the EXR / _normal.exr / _ids.npy that
# `vircam depth` writes for the same mesh file, camera and poses (the same BVH, built the same way
# from the same file, and the same kernel: nothing is allowed to differ); the analytic distances
# of a box room (float32 ray casting: 2e-5 relative, the engine's own GPU test bound); the CPU
# reference (RaycastCpu) on every pixel; pose and mesh argument forms; clear errors.
import numpy as np
import pytest

import vircam

LO, HI = np.array([-2.0, -1.0, -3.0]), np.array([3.0, 1.5, 2.0])


def box_room(n=2):
    """The six faces of the box [LO, HI], each split into n x n quads: (positions, triangles)."""
    positions, triangles = [], []
    for axis in range(3):
        u, v = [a for a in range(3) if a != axis]
        for side in (LO[axis], HI[axis]):
            base = len(positions)
            for i in range(n + 1):
                for j in range(n + 1):
                    p = np.zeros(3)
                    p[axis] = side
                    p[u] = LO[u] + (HI[u] - LO[u]) * i / n
                    p[v] = LO[v] + (HI[v] - LO[v]) * j / n
                    positions.append(p)
            for i in range(n):
                for j in range(n):
                    a, b, c, d = (base + i * (n + 1) + j, base + (i + 1) * (n + 1) + j,
                                  base + (i + 1) * (n + 1) + j + 1, base + i * (n + 1) + j + 1)
                    triangles += [(a, b, c), (a, c, d)]
    return np.array(positions, np.float32), np.array(triangles, np.uint32)


def write_obj(path, positions, triangles):
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in positions.astype(np.float64)]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in triangles]
    path.write_text("\n".join(lines) + "\n")


def world_from_cam(yaw, pitch, roll, center):
    m = np.eye(4)
    m[:3, :3] = vircam.rotation_from_yaw_pitch_roll(yaw, pitch, roll)
    m[:3, 3] = center
    return m


POSES = {"a.jpg": vircam.Pose.from_world_from_cam(world_from_cam(30, 0, 0, (0.5, 0.2, -0.4))),
         "seq/b.jpg": vircam.Pose.from_world_from_cam(world_from_cam(-70, 20, 5, (-1, 0, 1))),
         "c.jpg": vircam.Pose.from_world_from_cam(world_from_cam(150, -35, 12, (2.1, -0.6, 1.3)))}
PINHOLE = vircam.Camera.from_params("pinhole", 40, 30, dict(fx=20, fy=20, cx=20, cy=15))


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    d = tmp_path_factory.mktemp("room")
    positions, triangles = box_room(2)
    write_obj(d / "room.obj", positions, triangles)
    vircam.write_poses(d / "poses.txt", POSES, "hloc")
    PINHOLE.save(d / "pin.yaml")
    return d


@pytest.fixture(scope="module")
def scene(room):
    return vircam.RaycastScene(vircam.read_mesh(room / "room.obj"))


@pytest.mark.parametrize("camera,kind", [("equirect:64x32", "range"), ("pin.yaml", "z")])
def test_depth_equals_the_cli_bit_for_bit(room, scene, cli, camera, kind):
    out = room / f"out_{kind}"
    cli("depth", "--mesh", room / "room.obj", "--camera", room / camera if camera.endswith("yaml") else camera,
        "--poses", room / "poses.txt", "--format", "hloc", "--out", out, "--kind", kind, "--ids", "--normals")
    cam = vircam.Camera(str(room / camera)) if camera.endswith("yaml") else vircam.Camera(camera)
    r = scene.depth(cam, vircam.read_poses(room / "poses.txt", "hloc"), kind=kind, ids=True, normals=True)
    assert r["depth"].shape == (3, cam.height, cam.width) and r["depth"].dtype == np.float32
    assert r["normals"].shape == (3, cam.height, cam.width, 3)
    for j, name in enumerate(POSES):
        stem = out / name.removesuffix(".jpg")
        exr = vircam.read_image(f"{stem}.exr")
        assert exr.dtype == np.float32 and exr.shape == (cam.height, cam.width, 1)
        assert r["depth"][j].tobytes() == exr[..., 0].tobytes()
        assert r["normals"][j].tobytes() == vircam.read_image(f"{stem}_normal.exr").tobytes()
        ids = np.load(f"{stem}_ids.npy")
        np.testing.assert_array_equal(r["ids"][j], ids)
        np.testing.assert_array_equal(r["mask"][j], np.where(ids == 0xFFFFFFFF, 0, 255))
    assert r["mask"].all()  # inside a closed room every ray hits


def analytic_range(pose, rays):
    """The box room's range along unit camera rays (..., 3), in float64."""
    d = rays @ pose.world_from_cam()[:3, :3].T
    c = pose.center_in_world
    with np.errstate(divide="ignore"):
        t = np.where(d > 0, (HI - c) / d, np.where(d < 0, (LO - c) / d, np.inf))
    return t.min(axis=-1)


def pixel_centres(cam):
    x, y = np.meshgrid(np.arange(cam.width) + 0.5, np.arange(cam.height) + 0.5)
    return np.stack([x, y], axis=-1)


@pytest.mark.parametrize("camera", ["equirect:64x32", "fisheye3"])
def test_depth_is_the_box_rooms_distance(scene, camera):
    cam = vircam.Camera(camera) if camera.startswith("equirect") else vircam.Camera.from_params(
        "double_sphere", 48, 40, dict(fx=10, fy=10, cx=24, cy=20, xi=-0.18, alpha=0.59), fov=195)
    rays, valid = cam.unproject(pixel_centres(cam))
    for pose in POSES.values():
        r = scene.depth(cam, pose, kind="range")
        assert r["depth"].shape == (cam.height, cam.width)
        want = analytic_range(pose, np.nan_to_num(rays))
        np.testing.assert_allclose(r["depth"][valid], want[valid], rtol=2e-5)
        assert (r["depth"][~valid] == 0).all() and (r["mask"] == np.where(valid, 255, 0)).all()
        z = scene.depth(cam, pose.cam_from_world(), kind="z")["depth"]
        np.testing.assert_allclose(z[valid], (want * rays[..., 2])[valid], rtol=2e-5, atol=1e-6)


def test_gpu_equals_the_cpu_reference(room, scene):
    mesh = vircam.read_mesh(room / "room.obj")
    bvh = vircam.Bvh(mesh)
    poses = np.stack([p.cam_from_world() for p in POSES.values()])
    for cam in (vircam.Camera("equirect:64x32"), PINHOLE):
        gpu = scene.depth(cam, poses, ids=True, normals=True, barycentrics=True)
        cpu = vircam.raycast_cpu(bvh, cam, poses, ids=True, normals=True, barycentrics=True)
        one = vircam.raycast_cpu(bvh, cam, poses[1], ids=True, normals=True, barycentrics=True)
        for key in cpu:
            np.testing.assert_array_equal(one[key], cpu[key][1])  # the single-pose (capsule) path
        np.testing.assert_array_equal(gpu["mask"], cpu["mask"])
        np.testing.assert_allclose(gpu["depth"], cpu["depth"], rtol=1e-5)
        same = gpu["ids"] == cpu["ids"]
        # a different triangle only where two triangles tie (a shared edge): the same depth
        assert (gpu["depth"][~same] == cpu["depth"][~same]).all()
        np.testing.assert_allclose(gpu["normals"][same], cpu["normals"][same], atol=1e-4)
        np.testing.assert_allclose(gpu["barycentrics"][same], cpu["barycentrics"][same], atol=1e-4)
        # barycentrics reproduce the hit point on the mesh's triangle
        tri = mesh.positions[mesh.triangles[gpu["ids"][0]]]  # (H, W, 3 vertices, 3)
        u, v = gpu["barycentrics"][0][..., :1], gpu["barycentrics"][0][..., 1:]
        hit = (1 - u - v) * tri[..., 0, :] + u * tri[..., 1, :] + v * tri[..., 2, :]
        rays, valid = cam.unproject(pixel_centres(cam))
        pose = list(POSES.values())[0]
        expect = pose.center_in_world + gpu["depth"][0][..., None] * (rays @ pose.world_from_cam()[:3, :3].T)
        np.testing.assert_allclose(hit[valid], expect[valid], atol=1e-4)


def test_pose_forms_and_module_function(room, scene):
    cam = vircam.Camera("equirect:32x16")
    poses = list(POSES.values())
    stacked = scene.depth(cam, poses)["depth"]
    assert stacked.shape == (3, 16, 32)
    np.testing.assert_array_equal(scene.depth(cam, np.stack([p.cam_from_world() for p in poses]))["depth"], stacked)
    np.testing.assert_array_equal(scene.depth(cam, poses, batch=1)["depth"], stacked)
    np.testing.assert_array_equal(scene.depth(cam, poses[2])["depth"], stacked[2])
    np.testing.assert_array_equal(vircam.depth(room / "room.obj", cam, poses)["depth"], stacked)
    np.testing.assert_array_equal(vircam.depth(scene, cam, poses)["depth"], stacked)
    assert set(scene.depth(cam, poses[0])) == {"depth", "mask"}
    # a mesh from arrays: the same surface, the same depth (only the tessellation differs)
    positions, triangles = box_room(3)
    mesh = vircam.Mesh(positions, triangles)
    assert mesh.triangle_count == 6 * 9 * 2 and mesh.positions.shape == (6 * 16, 3)
    np.testing.assert_allclose(vircam.depth(mesh, cam, poses)["depth"], stacked, rtol=2e-5)
    assert scene.triangle_count == 48 and scene.device_bytes > 0


def test_errors(tmp_path, scene):
    cam = vircam.Camera("equirect:16x8")
    with pytest.raises(RuntimeError, match="nope.obj"):
        vircam.read_mesh(tmp_path / "nope.obj")
    (tmp_path / "bad.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    with pytest.raises(RuntimeError, match="bad.obj"):
        vircam.read_mesh(tmp_path / "bad.obj")
    (tmp_path / "mesh.xyz").write_text("nothing")
    with pytest.raises(RuntimeError, match="mesh.xyz"):
        vircam.RaycastScene(tmp_path / "mesh.xyz")
    with pytest.raises(ValueError, match=r"Mesh: triangle 0 uses vertex 5"):
        vircam.Mesh(np.zeros((3, 3)), [[0, 1, 5]])
    with pytest.raises(ValueError, match=r"positions must have shape \(N, 3\), got \(3, 2\)"):
        vircam.Mesh(np.zeros((3, 2)), [[0, 1, 2]])
    with pytest.raises(ValueError, match=r"shape \(3, 4\)"):
        scene.depth(cam, np.eye(4)[:3])
    with pytest.raises(ValueError, match=r"shape \(2, 3, 4\)"):
        scene.depth(cam, np.zeros((2, 3, 4)))
    with pytest.raises(ValueError, match="not a rotation"):
        scene.depth(cam, np.diag([2.0, 1, 1, 1]))
    with pytest.raises(ValueError, match="last row"):
        scene.depth(cam, np.ones((4, 4)))
    with pytest.raises(ValueError, match="kind 'depth': use range or z"):
        scene.depth(cam, np.eye(4), kind="depth")
    with pytest.raises(ValueError, match="t_max"):
        scene.depth(cam, np.eye(4), t_min=2, t_max=1)
    with pytest.raises(TypeError, match="poses must be"):
        scene.depth(cam, 3)
    with pytest.raises(RuntimeError, match="unknown camera 'nope'"):
        scene.depth("nope", np.eye(4))
    assert scene.depth(cam, np.eye(4))["mask"].all()  # still works afterwards

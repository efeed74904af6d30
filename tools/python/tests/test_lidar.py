# vircam.lidar_scan on NumPy: a VLP-16 from inside a box room gives the analytic wall distance per
# ray (1e-4 m without noise) at the preset's beam elevations; the GPU caster equals the CPU one;
# a moving scan's points lie on the walls through their firing poses; read_lidar_scan gives back
# exactly what `vircam lidar` wrote for the same scene, trajectory and seed; clear errors.
import numpy as np
import pytest

import vircam

LO, HI = np.array([-5.0, -4.0, -1.5]), np.array([5.0, 3.0, 2.5])


def box_room():
    """The six faces of the box [LO, HI] as 12 triangles: (positions, triangles)."""
    positions = np.array([[x, y, z] for x in (LO[0], HI[0]) for y in (LO[1], HI[1]) for z in (LO[2], HI[2])], np.float32)
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    triangles = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    return positions, np.array(triangles, np.uint32)


def room_range(o, d):
    """Distance along unit rays d (N, 3) from o to the room's walls."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(d > 0, (HI - o) / d, np.where(d < 0, (LO - o) / d, np.inf))
    return t.min(axis=1)


def at(t):
    """sensor_from_world of a sensor at t with the world's axes."""
    m = np.eye(4)
    m[:3, 3] = -np.asarray(t)
    return m


def wall_distance(p):
    return np.minimum(np.abs(p - LO), np.abs(p - HI)).min(axis=1)


@pytest.fixture(scope="module")
def room():
    return vircam.Mesh(*box_room())


def test_box_room_ranges_and_elevations(room):
    o = np.array([0.3, -0.2, 0.1])
    s = vircam.lidar_scan(room, at(o), preset="vlp16", noise=0)
    preset = vircam.lidar_presets()["vlp16"]
    assert s["points"].shape == (16 * 1800, 3)
    assert s["ring"].dtype == np.uint16 and s["points"].dtype == np.float32
    p = s["points"].astype(np.float64)
    r = np.linalg.norm(p, axis=1)
    np.testing.assert_allclose(np.degrees(np.arcsin(p[:, 2] / r)), np.array(preset["elevations_deg"])[s["ring"]], atol=1e-4)
    np.testing.assert_allclose(r, room_range(o, p / r[:, None]), atol=1e-4)
    assert np.all((s["intensity"] > 0) & (s["intensity"] <= 1))
    cpu = vircam.lidar_scan(room, at(o), preset="vlp16", noise=0, cpu=True)
    np.testing.assert_array_equal(cpu["ring"], s["ring"])
    np.testing.assert_allclose(cpu["points"], s["points"], atol=1e-5)


def test_motion_and_deskew(room):
    a, b = at([-1, 0, 0]), at([-0.8, 0, 0])
    s0, s1 = vircam.lidar_scan(room, [a, b], preset="hdl32", noise=0)
    assert len(s1["ring"]) == 32 * 2250  # the last scan stands still
    # The sensor moves 0.2 m along x in 0.1 s: the firing pose is the start pose + 2 m/s * time.
    world = s0["points"].astype(np.float64) + np.array([-1, 0, 0]) + np.outer(s0["time"] / 0.1, [0.2, 0, 0])
    assert wall_distance(world).max() < 1e-4
    assert wall_distance(s0["points"] + np.array([-1, 0, 0])).max() > 0.15
    d = vircam.lidar_scan(room, [a, b], preset="hdl32", noise=0, deskew=True)[0]
    assert wall_distance(d["points"] + np.array([-1, 0, 0])).max() < 1e-4


def test_matches_the_command_line(room, cli, tmp_path):
    positions, triangles = box_room()
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in positions.astype(np.float64)]
    lines += [f"f {i + 1} {j + 1} {k + 1}" for i, j, k in triangles]
    (tmp_path / "room.obj").write_text("\n".join(lines) + "\n")
    # hloc camera poses; the lidar's axes are the camera's turned (vircam.lidar_from_camera_axes).
    (tmp_path / "traj.txt").write_text("a 1 0 0 0 0.1 0 0\nb 1 0 0 0 0.2 0 0.05\n")
    cli("lidar", "--scene", tmp_path / "room.obj", "--trajectory", tmp_path / "traj.txt", "--out", tmp_path / "out",
        "--seed", 4, "--dropout", 0.1)
    sensor_from_world = list(vircam.read_poses(tmp_path / "out/lidar/poses.txt", "hloc").values())
    np.testing.assert_allclose(sensor_from_world[0].cam_from_world()[:3, :3], vircam.lidar_from_camera_axes(), atol=1e-12)
    scans = vircam.lidar_scan(vircam.read_scene(tmp_path / "room.obj"), sensor_from_world, seed=4, dropout=0.1)
    for k, s in enumerate(scans):
        f = vircam.read_lidar_scan(tmp_path / f"out/lidar/scans/{k:05d}.ply")
        for key in ("points", "time", "intensity", "ring"):
            np.testing.assert_array_equal(f[key], s[key])
        assert 0.85 < len(f["ring"]) / (16 * 1800) < 0.95  # dropout 0.1


def test_errors(room):
    bad = at([0, 0, 0])
    bad[0, 3] = np.nan
    with pytest.raises(ValueError, match="not finite"):
        vircam.lidar_scan(room, bad)
    with pytest.raises(ValueError, match="dropout"):
        vircam.lidar_scan(room, at([0, 0, 0]), dropout=1.0)
    with pytest.raises(ValueError, match="vlp16, hdl32"):
        vircam.lidar_scan(room, at([0, 0, 0]), preset="os1")
    with pytest.raises(TypeError, match="vircam.Scene or a vircam.Mesh"):
        vircam.lidar_scan("room", at([0, 0, 0]))
    far = vircam.lidar_scan(room, at([500, 0, 0]))
    assert far["points"].shape == (0, 3)

# Pose files and the 360Loc layout from Python: the values a file holds, by hand-computed
# expectations (docs/formats.md), and write -> read round trips.
import json

import numpy as np
import pytest

import vircam


def test_hloc_and_360loc_txt_read_as_cam_from_world(tmp_path):
    # A camera at centre c = (1, 2, 3), turned 90 degrees about y (world_from_cam rotation).
    q_wc = np.array([np.cos(np.pi / 4), 0, np.sin(np.pi / 4), 0])
    (tmp_path / "loc.txt").write_text("# name x y z qw qx qy qz\na.jpg 1 2 3 %r %r %r %r\n" % tuple(q_wc))
    poses = vircam.read_poses(tmp_path / "loc.txt", "360loc-txt")
    assert list(poses) == ["a.jpg"]
    p = poses["a.jpg"]
    r_wc = np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]], float)
    np.testing.assert_allclose(p.rotation_matrix, r_wc.T, atol=1e-12)
    np.testing.assert_allclose(p.center_in_world, [1, 2, 3], atol=1e-12)
    np.testing.assert_allclose(p.translation, -r_wc.T @ [1, 2, 3], atol=1e-12)
    np.testing.assert_allclose(p.world_from_cam()[:3, 3], [1, 2, 3], atol=1e-12)
    np.testing.assert_allclose(p.cam_from_world() @ p.world_from_cam(), np.eye(4), atol=1e-12)

    vircam.write_poses(tmp_path / "h.txt", poses, "hloc")
    fields = (tmp_path / "h.txt").read_text().split()
    assert fields[0] == "a.jpg"
    np.testing.assert_allclose([float(v) for v in fields[1:5]], p.rotation, atol=1e-15)
    np.testing.assert_allclose([float(v) for v in fields[5:8]], p.translation, atol=1e-15)
    back = vircam.read_poses(tmp_path / "h.txt", "hloc")["a.jpg"]
    np.testing.assert_array_equal(back.rotation, p.rotation)
    np.testing.assert_array_equal(back.translation, p.translation)


def test_360loc_json_and_the_scene_layout(tmp_path):
    scene = tmp_path / "atrium"
    seq = scene / "mapping" / "daytime_360_0"
    (seq / "image").mkdir(parents=True)
    world_from_cam = np.eye(4)
    world_from_cam[:3, 3] = [4, 5, 6]
    (seq / "camera_pose.json").write_text(json.dumps({"0001.jpg": world_from_cam.tolist()}))
    (seq / "image" / "0001.jpg").write_bytes(b"")
    (scene / "camera_config").mkdir()
    vircam.Camera.preset("pinhole").save(scene / "camera_config" / "pinhole.yaml")
    s = vircam.open_loc360_scene(scene)
    assert s.cameras["pinhole"] == vircam.Camera.preset("pinhole")
    [m] = s.find("mapping")
    assert (m.name, m.camera, m.time, m.index, m.images) == ("daytime_360_0", "360", "day", 0, ["0001.jpg"])
    poses = vircam.read_poses(m.camera_pose_json, "360loc-json")
    np.testing.assert_allclose(poses["0001.jpg"].center_in_world, [4, 5, 6])
    assert s.find("query_camera", "pinhole") == []
    with pytest.raises(ValueError, match="kind 'query'"):
        s.find("query")


def test_pose_constructors():
    p = vircam.Pose(rotation=(2, 0, 0, 0), translation=(1, 0, 0))  # normalized
    np.testing.assert_array_equal(p.rotation, [1, 0, 0, 0])
    m = np.eye(4)
    m[:3, :3] = vircam.rotation_from_yaw_pitch_roll(30, 0, 0)
    m[:3, 3] = [1, 2, 3]
    np.testing.assert_allclose(vircam.Pose.from_world_from_cam(m).world_from_cam(), m, atol=1e-12)
    np.testing.assert_allclose(vircam.Pose.from_cam_from_world(m).cam_from_world(), m, atol=1e-12)

# The 360Loc metrics from Python: pose errors by hand, and evaluate_scene equal to `vircam eval`'s
# metrics.json on a tiny scene made here (the numbers of tests/e2e/eval_cli_test.cpp).
import json

import numpy as np
import pytest

import vircam


def at(x, yaw_deg):
    """A camera at (x, 0, 0), turned yaw_deg about the world z axis (world_from_cam)."""
    m = np.eye(4)
    c, s = np.cos(np.radians(yaw_deg)), np.sin(np.radians(yaw_deg))
    m[:2, :2] = [[c, -s], [s, c]]
    m[0, 3] = x
    return vircam.Pose.from_world_from_cam(m)


def test_pose_error_by_hand():
    e = vircam.pose_error(at(0, 0), at(3, 0))
    assert e.translation_m == pytest.approx(3) and e.rotation_deg == pytest.approx(0, abs=1e-9)
    e = vircam.pose_error(at(1, 10), at(1, 55))
    assert e.translation_m == pytest.approx(0, abs=1e-12) and e.rotation_deg == pytest.approx(45)
    assert vircam.loc360_thresholds() == [(0.25, 2), (0.5, 5), (5, 10)]


@pytest.fixture
def scene(tmp_path):
    s = tmp_path / "atrium"
    (s / "mapping/daytime_360_0").mkdir(parents=True)
    vircam.write_poses(s / "mapping/daytime_360_0/camera_pose.json", {"m0.jpg": at(0, 0), "m1.jpg": at(30, 0)}, "360loc-json")
    for seq in ("query_360/daytime_360_1", "query_360/nighttime_360_1", "query_fisheye1/daytime_fisheye1_1"):
        (s / seq).mkdir(parents=True)
        vircam.write_poses(s / seq / "camera_pose.json", {"q0.jpg": at(1, 0), "q1.jpg": at(29, 90)}, "360loc-json")
    (tmp_path / "res/query_360").mkdir(parents=True)
    vircam.write_poses(tmp_path / "res/query_360/daytime_360_1.txt", {"q0.jpg": at(1.1, 1), "q1.jpg": at(29.4, 94)}, "hloc")
    vircam.write_poses(tmp_path / "res/query_360/nighttime_360_1.txt", {"q0.jpg": at(1, 0)}, "hloc")
    (tmp_path / "pairs.txt").write_text(
        "query_360/daytime_360_1/image/q0.jpg mapping/daytime_360_0/image/m1.jpg\n"
        "query_360/daytime_360_1/image/q0.jpg mapping/daytime_360_0/image/m0.jpg\n"
        "query_360/daytime_360_1/image/q1.jpg mapping/daytime_360_0/image/m1.jpg\n")
    return s


def test_evaluate_scene_equals_the_cli(tmp_path, scene, cli):
    r = vircam.evaluate_scene(scene, tmp_path / "res", pairs=[tmp_path / "pairs.txt"], ks=[1, 2])
    g = r.groups
    assert [(x.camera, x.time) for x in g] == [("360", "day"), ("360", "night"), ("360", "all"),
                                               ("fisheye1", "day"), ("fisheye1", "all")]
    assert g[0].accuracy == [0.5, 1, 1]  # q1's 0.4 m / 4 deg is within levels 2 and 3
    assert g[0].median_translation_m == pytest.approx(0.25) and g[0].median_rotation_deg == pytest.approx(2.5)
    assert g[0].retrieval.recall == [0.5, 1] and g[0].retrieval.precision == [0.5, 0.5]
    assert g[1].median_translation_m == float("inf")
    assert (g[2].queries, g[2].localized, g[3].localized) == (4, 3, 0)
    assert r.query_errors["query_360/nighttime_360_1/q1.jpg"] is None
    assert r.query_errors["query_360/daytime_360_1/q0.jpg"].translation_m == pytest.approx(0.1)
    assert vircam.read_pairs(tmp_path / "pairs.txt")["query_360/daytime_360_1/image/q0.jpg"] == [
        "mapping/daytime_360_0/image/m1.jpg", "mapping/daytime_360_0/image/m0.jpg"]

    cli("eval", scene, "--results", tmp_path / "res", "--out", tmp_path / "report", "--pairs", tmp_path / "pairs.txt",
        "--k", "1,2")
    assert r.metrics_json() == (tmp_path / "report/metrics.json").read_text()
    assert r.table_markdown() == (tmp_path / "report/table.md").read_text()
    r.write(tmp_path / "report_py")
    assert json.loads((tmp_path / "report_py/metrics.json").read_text()) == json.loads(r.metrics_json())


def test_evaluate_scene_errors(tmp_path, scene):
    with pytest.raises(ValueError):
        vircam.evaluate_scene(scene, tmp_path / "res", ks=[0])
    (tmp_path / "bad_pairs.txt").write_text("a b c\n")
    with pytest.raises(RuntimeError, match="bad_pairs.txt:1: expected 2 fields"):
        vircam.evaluate_scene(scene, tmp_path / "res", pairs=[tmp_path / "bad_pairs.txt"])

# `budget.py reconstruct` (docs/ground_truth.md, The error budget): a reference's camera pose is the
# registered lidar trajectory interpolated at the frame's time, composed with the extrinsic; a frame
# outside the scans is refused, not clamped to the last scan (which left a reference 0.45 m off).
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

BUDGET = Path(__file__).resolve().parent / "budget.py"
sys.path.insert(0, str(BUDGET.parent))
import budget  # noqa: E402


def make_run(root, frame_times):
    """Scans every 0.1 s along world x at 1 m per scan (lidar = camera, identity extrinsic), and a
    mapping sequence of frames at `frame_times`."""
    data, work = root / "data", root / "work"
    (data / "lidar").mkdir(parents=True)
    (data / "camera_config").mkdir()
    (data / "query_360").mkdir()
    seq = data / "mapping" / "daytime_360_0"
    (seq / "image").mkdir(parents=True)
    names = [f"{i:05d}.jpg" for i in range(len(frame_times))]
    rig = {"lidar_from_camera_matrix": np.eye(4).tolist(), "scan_period_s": 0.1,
           "mapping_frames": [{"name": f"mapping/daytime_360_0/image/{n}", "time_s": t} for n, t in zip(names, frame_times)]}
    (data / "lidar" / "rig.json").write_text(json.dumps(rig))
    (seq / "camera_pose.json").write_text(json.dumps({n: np.eye(4).tolist() for n in names}))
    scans = []
    for j in range(3):
        world_from_lidar = budget.make(np.eye(3), [float(j), 0.0, 0.0])
        scans.append((f"scans/{j:05d}.ply", np.linalg.inv(world_from_lidar)))
    budget.write_hloc(work / "reg" / "poses.txt", scans)
    return data, work, root / "rec"


def reconstruct(data, work, rec):
    return subprocess.run([sys.executable, str(BUDGET), "reconstruct", str(data), str(work), str(rec),
                           "--rotation-deg", "0", "--translation-m", "0"], capture_output=True, text=True)


def test_frames_are_interpolated_between_their_scans(tmp_path):
    data, work, rec = make_run(tmp_path, [0.0, 0.05, 0.125, 0.2])
    r = reconstruct(data, work, rec)
    assert r.returncode == 0, r.stderr
    poses = budget.read_json_poses(rec / "mapping" / "daytime_360_0" / "camera_pose.json")
    centres = [float(poses[f"{i:05d}.jpg"][0, 3]) for i in range(4)]
    np.testing.assert_allclose(centres, [0.0, 0.5, 1.25, 2.0], atol=1e-9)  # x = 10 m/s * t


def test_a_frame_after_the_last_scan_is_refused(tmp_path):
    data, work, rec = make_run(tmp_path, [0.0, 0.21])  # the last scan starts at 0.2 s
    r = reconstruct(data, work, rec)
    assert r.returncode != 0
    assert "daytime_360_0/00001.jpg: its time 0.210 s is outside the scans' 0 .. 0.200 s" in r.stderr, r.stderr
    assert not (rec / "mapping" / "daytime_360_0" / "camera_pose.json").exists()

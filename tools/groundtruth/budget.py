#!/usr/bin/env python3
"""The pose arithmetic and the table of tools/groundtruth/budget.sh (docs/ground_truth.md).

  budget.py query-trajectories DATA OUT
      for every query_360/<seq>: the rig's lidar poses at the query frames
      (world_from_lidar = world_from_camera * camera_from_lidar, rig.json), as OUT/<seq>.txt in
      hloc form (lidar_from_world), for `vircam lidar --trajectory-frame lidar`.
  budget.py reconstruct DATA WORK REC [--rotation-deg 0.5] [--translation-m 0.02] [--seed 0]
      writes the scene folder REC whose ground truth is the reconstructed one: the references'
      camera_pose.json from the registered mapping trajectory (WORK/reg/poses.txt, interpolated at
      each frame's time in rig.json) composed with a camera-lidar extrinsic perturbed by the given
      rotation and translation (a seeded random axis and direction); the 360° queries' from their
      registered scans (WORK/qreg/<seq>/poses.txt) with the same extrinsic; the crops' from their
      frames' (the crop's rotation in its frame kept). Images and camera files are links to DATA's.
      The references' depth is left to `vircam depth` on the fused mesh.
  budget.py table WORK
      the error-budget table from the three evaluations' metrics.json and the registration and
      depth-error JSON files.
Poses: 360Loc's camera_pose.json is name -> 4x4 world_from_cam; hloc text is cam_from_world
(docs/formats.md).
"""
import argparse
import json
import math
import os
import sys
from pathlib import Path

import numpy as np


def quat_to_matrix(w, x, y, z):
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def matrix_to_quat(r):
    # Shepperd's method, w >= 0.
    t = np.trace(r)
    if t > 0:
        s = math.sqrt(t + 1) * 2
        q = [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = math.sqrt(1 + r[i, i] - r[j, j] - r[k, k]) * 2
        q = [0.0] * 4
        q[0] = (r[k, j] - r[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (r[j, i] + r[i, j]) / s
        q[1 + k] = (r[k, i] + r[i, k]) / s
    q = np.array(q)
    return q if q[0] >= 0 else -q


def make(r, t):
    m = np.eye(4)
    m[:3, :3] = r
    m[:3, 3] = t
    return m


def read_hloc(path):
    out = []
    for line in Path(path).read_text().splitlines():
        f = line.split()
        if not f or f[0].startswith("#"):
            continue
        v = [float(x) for x in f[1:8]]
        out.append((f[0], make(quat_to_matrix(*v[:4]), v[4:7])))  # cam_from_world
    return out


def write_hloc(path, poses):
    lines = []
    for name, cam_from_world in poses:
        q = matrix_to_quat(cam_from_world[:3, :3])
        t = cam_from_world[:3, 3]
        lines.append(" ".join([name] + [repr(float(x)) for x in list(q) + list(t)]))
    atomic_write(path, "\n".join(lines) + "\n")


def read_json_poses(path):
    return {k: np.array(v, dtype=float) for k, v in json.loads(Path(path).read_text()).items()}  # world_from_cam


def write_json_poses(path, poses):
    atomic_write(path, json.dumps({k: [[float(x) for x in row] for row in m] for k, m in poses.items()}, indent=1) + "\n")


def atomic_write(path, text):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.{os.getpid()}")
    tmp.write_text(text)
    os.replace(tmp, path)


def rig_lidar_from_camera(data):
    rig = json.loads((Path(data) / "lidar" / "rig.json").read_text())
    return np.array(rig["lidar_from_camera_matrix"], dtype=float), rig


def slerp_pose(a, b, s):
    """world_from_x between a and b (4x4): rotation slerped, translation linear."""
    qa, qb = matrix_to_quat(a[:3, :3]), matrix_to_quat(b[:3, :3])
    if np.dot(qa, qb) < 0:
        qb = -qb
    d = min(1.0, float(np.dot(qa, qb)))
    th = math.acos(d)
    q = qa if th < 1e-12 else (math.sin((1 - s) * th) * qa + math.sin(s * th) * qb) / math.sin(th)
    return make(quat_to_matrix(*q), (1 - s) * a[:3, 3] + s * b[:3, 3])


def perturbation(rotation_deg, translation_m, seed):
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    a = math.radians(rotation_deg)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    r = np.eye(3) + math.sin(a) * k + (1 - math.cos(a)) * k @ k
    return make(r, translation_m * direction)


def query_sequences(data):
    return sorted(p.name for p in (Path(data) / "query_360").iterdir() if (p / "camera_pose.json").exists())


def cmd_query_trajectories(a):
    lidar_from_camera, _ = rig_lidar_from_camera(a.data)
    for seq in query_sequences(a.data):
        poses = read_json_poses(Path(a.data) / "query_360" / seq / "camera_pose.json")
        out = [(name, lidar_from_camera @ np.linalg.inv(w)) for name, w in poses.items()]
        write_hloc(Path(a.out) / f"{seq}.txt", out)
        print(f"{seq}: {len(out)} query lidar poses")


def cmd_reconstruct(a):
    data, work, rec = Path(a.data), Path(a.work), Path(a.rec)
    lidar_from_camera, rig = rig_lidar_from_camera(data)
    # The calibration error: the rig's extrinsic as the benchmark would have estimated it.
    lidar_from_camera_est = lidar_from_camera @ perturbation(a.rotation_deg, a.translation_m, a.seed)
    period = float(rig["scan_period_s"])
    est = [np.linalg.inv(m) for _, m in read_hloc(work / "reg" / "poses.txt")]  # world_from_lidar per scan
    rec.mkdir(parents=True, exist_ok=True)
    for name in ["camera_config"]:
        link = rec / name
        if not link.exists():
            link.symlink_to((data / name).resolve())
    # References.
    frames = {Path(f["name"]).name: float(f["time_s"]) for f in rig["mapping_frames"]}
    for seq_dir in sorted((data / "mapping").iterdir()):
        exact = read_json_poses(seq_dir / "camera_pose.json")
        out = {}
        for name in exact:
            x = frames[name] / period
            if x < 0 or x > len(est) - 1 + 1e-9:  # no scan after it (or before): nothing to interpolate
                sys.exit(f"{seq_dir.name}/{name}: its time {frames[name]:.3f} s is outside the scans' "
                         f"0 .. {(len(est) - 1) * period:.3f} s; the lidar must cover every frame")
            j = min(int(math.floor(x)), len(est) - 1)
            s = x - j
            w_lidar = est[j] if j + 1 >= len(est) else slerp_pose(est[j], est[j + 1], s)
            out[name] = w_lidar @ lidar_from_camera_est
        d = rec / "mapping" / seq_dir.name
        d.mkdir(parents=True, exist_ok=True)
        write_json_poses(d / "camera_pose.json", out)
        if not (d / "image").exists():
            (d / "image").symlink_to((seq_dir / "image").resolve())
    # 360° queries, and the crops cut from them.
    frame_rec = {}
    for seq in query_sequences(data):
        exact = read_json_poses(data / "query_360" / seq / "camera_pose.json")
        reg = read_hloc(work / "qreg" / seq / "poses.txt")
        assert len(reg) == len(exact), f"{seq}: {len(reg)} registered scans for {len(exact)} queries"
        out = {name: np.linalg.inv(m) @ lidar_from_camera_est for name, (_, m) in zip(exact.keys(), reg)}
        d = rec / "query_360" / seq
        d.mkdir(parents=True, exist_ok=True)
        write_json_poses(d / "camera_pose.json", out)
        if not (d / "image").exists():
            (d / "image").symlink_to((data / "query_360" / seq / "image").resolve())
        time = seq.split("_")[0]
        k = seq.split("_")[-1]
        for name in exact:
            frame_rec[(time, k, Path(name).stem)] = (exact[name], out[name])
    for qdir in sorted(data.glob("query_*")):
        if qdir.name == "query_360":
            continue
        cam = qdir.name[len("query_"):]
        for seq_dir in sorted(p for p in qdir.iterdir() if (p / "camera_pose.json").exists()):
            time, k = seq_dir.name.split("_")[0], seq_dir.name.split("_")[-1]
            exact = read_json_poses(seq_dir / "camera_pose.json")
            out = {}
            for name, w_crop in exact.items():
                w_frame_exact, w_frame_rec = frame_rec[(time, k, Path(name).stem.rsplit("_", 1)[0])]
                out[name] = w_frame_rec @ np.linalg.inv(w_frame_exact) @ w_crop
            d = rec / qdir.name / seq_dir.name
            d.mkdir(parents=True, exist_ok=True)
            write_json_poses(d / "camera_pose.json", out)
            if not (d / "image").exists():
                (d / "image").symlink_to((seq_dir / "image").resolve())
    print(f"{rec}: reconstructed ground truth (extrinsic off by {a.rotation_deg} deg, {a.translation_m} m)")


def pose_errors(est_json, ref_json):
    """Per-frame centre distance (m) and rotation angle (deg) between two camera_pose.json."""
    e, r = read_json_poses(est_json), read_json_poses(ref_json)
    dt, dr = [], []
    for name, m in e.items():
        dt.append(float(np.linalg.norm(m[:3, 3] - r[name][:3, 3])))
        c = (np.trace(r[name][:3, :3].T @ m[:3, :3]) - 1) / 2
        dr.append(math.degrees(math.acos(max(-1.0, min(1.0, c)))))
    return dt, dr


def cmd_table(a):
    work = Path(a.work)
    reg = json.loads((work / "reg" / "trajectory_error.json").read_text())
    print("## Registration (mapping scans, against the exact lidar poses)\n")
    print("| | ATE RMSE (m) | ATE max (m) | ATE Umeyama-aligned (m) | RPE per scan (m / deg) | the odometry guess's ATE (m) |")
    print("|---|---|---|---|---|---|")
    print(f"| mapping, {reg['scans']} scans | {reg['ate_m']['rmse']:.4f} | {reg['ate_m']['max']:.4f} | {reg['ate_aligned_m']['rmse']:.4f} | "
          f"{reg['rpe_translation_m']['rmse']:.4f} / {reg['rpe_rotation_deg']['rmse']:.4f} | {reg['guess_ate_m']['rmse']:.4f} |")
    for q in sorted((work / "qreg").iterdir()):
        j = json.loads((q / "trajectory_error.json").read_text())
        print(f"| {q.name}, {j['scans']} scans aligned to the map | {j['ate_m']['rmse']:.4f} | {j['ate_m']['max']:.4f} | "
              f"{j['ate_aligned_m']['rmse']:.4f} | — | {j['guess_ate_m']['rmse']:.4f} |")
    data, rec = Path(a.data), Path(a.rec)
    print("\n## Camera ground truth (reconstructed against exact: registration + the perturbed extrinsic)\n")
    print("| poses | median / max centre error (m) | median / max rotation error (deg) |")
    print("|---|---|---|")
    for f in sorted(rec.glob("*/*/camera_pose.json")):
        rel = f.relative_to(rec)
        dt, dr = pose_errors(f, data / rel)
        print(f"| {rel.parent} | {np.median(dt):.4f} / {max(dt):.4f} | {np.median(dr):.3f} / {max(dr):.3f} |")
    print("\n## Reference depth against exact depth\n")
    print("| depth maps | median abs (m) | p95 abs (m) | within 1 cm | within 5 cm | holes |")
    print("|---|---|---|---|---|---|")
    for label, name in [("fused mesh at the exact poses", "depth_error_mesh.json"),
                        ("fused mesh at the reconstructed poses (what localization uses)", "depth_error_rec.json")]:
        p = work / name
        if p.exists():
            d = json.loads(p.read_text())
            print(f"| {label} | {d['median_m']:.4f} | {d['p95_m']:.4f} | {100 * d['within_1cm']:.1f}% | {100 * d['within_5cm']:.1f}% | {100 * d['holes']:.1f}% |")
    print("\n## Localization accuracy: exact against reconstructed ground truth\n")
    runs = [("(a) exact truth and depth", "eval_exact"),
            ("(b) reconstructed, scored against the exact truth", "eval_rec_vs_exact"),
            ("(b) reconstructed, scored against the reconstructed truth (the benchmark's view)", "eval_rec_vs_rec")]
    rows = []
    for label, d in runs:
        m = json.loads((work / d / "metrics.json").read_text())
        rows.append((label, m))
    print(format_accuracy(rows))


def format_accuracy(rows):
    """One line per run and camera (day and night together): eval's metrics.json groups."""
    out = ["| ground truth | camera | (0.25 m, 2°) | (0.5 m, 5°) | (5 m, 10°) | median t (m) | median R (deg) | localized / queries |",
           "|---|---|---|---|---|---|---|---|"]
    for label, m in rows:
        for g in m["groups"]:
            if g["time"] != "all":
                continue
            levels = " | ".join(f"{100 * x:.1f}%" for x in g["accuracy"])
            t = g["median_translation_m"]
            r = g["median_rotation_deg"]
            t = f"{t:.4f}" if isinstance(t, (int, float)) else str(t)
            r = f"{r:.3f}" if isinstance(r, (int, float)) else str(r)
            out.append(f"| {label} | {g['camera']} | {levels} | {t} | {r} | {g['localized']} / {g['queries']} |")
    return "\n".join(out)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    q = sub.add_parser("query-trajectories")
    q.add_argument("data")
    q.add_argument("out")
    r = sub.add_parser("reconstruct")
    r.add_argument("data")
    r.add_argument("work")
    r.add_argument("rec")
    r.add_argument("--rotation-deg", type=float, default=0.5)
    r.add_argument("--translation-m", type=float, default=0.02)
    r.add_argument("--seed", type=int, default=0)
    t = sub.add_parser("table")
    t.add_argument("data")
    t.add_argument("work")
    t.add_argument("rec")
    a = p.parse_args()
    {"query-trajectories": cmd_query_trajectories, "reconstruct": cmd_reconstruct, "table": cmd_table}[a.cmd](a)


if __name__ == "__main__":
    sys.exit(main())

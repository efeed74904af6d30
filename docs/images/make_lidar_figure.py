#!/usr/bin/python3
"""docs/images/lidar_vlp16_hall.png: one VLP-16 scan of the synthetic hall, seen from above, coloured
by ring, beside the scan's points over its 0.1 s (time). Made with the built command line:
/usr/bin/python3 docs/images/make_lidar_figure.py [build/tools/vircam]
(needs python3-matplotlib python3-numpy). It runs `vircam synth --scene hall --lidar vlp16` into a
temporary folder and reads scan 5 and its pose from lidar/scans/00005.ply and lidar/poses.txt."""
import os
import subprocess
import sys
import tempfile

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

here = os.path.dirname(os.path.abspath(__file__))
vircam = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "..", "..", "build", "tools", "vircam")


def read_scan(path):
    """A `vircam lidar` PLY (docs/ground_truth.md): x y z time intensity (float32), ring (uint16)."""
    data = open(path, "rb").read()
    body = data[data.index(b"end_header\n") + len(b"end_header\n"):]
    dtype = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("time", "<f4"), ("intensity", "<f4"), ("ring", "<u2")])
    return np.frombuffer(body, dtype)


def quat_to_matrix(w, x, y, z):
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


with tempfile.TemporaryDirectory() as tmp:
    subprocess.run([vircam, "synth", "--scene", "hall", "--frames", "8", "--width", "64", "--queries", "1",
                    "--cameras", "", "--lidar", "vlp16", "--lidar-speed", "12", "--out", tmp], check=True,
                   stdout=subprocess.DEVNULL)
    k = 5
    scan = read_scan(os.path.join(tmp, "lidar", "scans", f"{k:05d}.ply"))
    line = open(os.path.join(tmp, "lidar", "poses.txt")).read().splitlines()[k].split()
    qw, qx, qy, qz, tx, ty, tz = map(float, line[1:])

# The points to the world through the scan's start pose (sensor_from_world: p_s = R p_w + t);
# the hall's world is y up, so the top view is (x, z).
R = quat_to_matrix(qw, qx, qy, qz)
p = np.stack([scan["x"], scan["y"], scan["z"]], axis=1).astype(np.float64)
world = (p - np.array([tx, ty, tz])) @ R
centre = -R.T @ np.array([tx, ty, tz])

fig, axes = plt.subplots(1, 2, figsize=(13, 5.2), dpi=100, gridspec_kw={"width_ratios": [1.45, 1]})
ax = axes[0]
sc = ax.scatter(world[:, 0], world[:, 2], c=scan["ring"], cmap="turbo", s=0.4, linewidths=0)
ax.plot(centre[0], centre[2], "k*", ms=12, label="sensor at the scan's start")
ax.set_aspect("equal")
ax.invert_yaxis()  # seen from above (world +y toward the reader): x right, z down
ax.set_xlabel("world x (m)")
ax.set_ylabel("world z (m)")
ax.set_title(f"VLP-16 scan {k} of the synthetic hall from above: {len(scan)} returns")
ax.legend(loc="upper right", fontsize=8)
fig.colorbar(sc, ax=ax, label="ring (0 = -15°, 15 = +15°)", fraction=0.04)
ax = axes[1]
az = np.degrees(np.arctan2(scan["y"], scan["x"]))
ax.scatter(scan["time"] * 1000, az, c=scan["ring"], cmap="turbo", s=0.3, linewidths=0)
ax.set_xlabel("firing time since the scan's start (ms)")
ax.set_ylabel("azimuth in the sensor frame (°, +y = left)")
ax.set_title("the head spins clockwise: azimuth -360° · t / 0.1 s")
fig.tight_layout()
out = os.path.join(here, "lidar_vlp16_hall.png")
fig.savefig(out)
print(out)

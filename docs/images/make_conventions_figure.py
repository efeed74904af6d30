#!/usr/bin/python3
"""docs/images/conventions.png: the camera frame and the equirect convention of docs/conventions.md,
drawn over the demo panorama. Run: /usr/bin/python3 docs/images/make_conventions_figure.py
(needs python3-matplotlib python3-numpy)."""
import os
import matplotlib
matplotlib.use("Agg")
import matplotlib.image as mpimg
import matplotlib.pyplot as plt
import numpy as np

here = os.path.dirname(os.path.abspath(__file__))
pano = mpimg.imread(os.path.join(here, "..", "..", "assets", "panoramas", "apollo17_equirect.png"))
H, W = pano.shape[:2]

fig, ax = plt.subplots(figsize=(10, 5.6), dpi=100)
ax.imshow(pano, cmap="gray", extent=(0, W, H, 0))
# Longitude / latitude grid from the formulas: lon = (u - W/2) 2pi/W, lat = (H/2 - v) pi/H.
for lon in range(-180, 181, 45):
    u = lon / 360.0 * W + W / 2
    ax.axvline(u, color="yellow", lw=0.6, alpha=0.8)
    ax.text(u, H + 40, f"{lon}°", ha="center", va="top", fontsize=8)
for lat in range(-90, 91, 45):
    v = H / 2 - lat / 180.0 * H
    ax.axhline(v, color="yellow", lw=0.6, alpha=0.8)
    ax.text(-20, v, f"{lat:+d}°", ha="right", va="center", fontsize=8)


def ray_to_px(x, y, z):
    lon = np.arctan2(x, z)
    lat = np.arctan2(-y, np.hypot(x, z))
    return lon * W / (2 * np.pi) + W / 2, H / 2 - lat * H / np.pi


for (ray, label, color) in [((0, 0, 1), "+z (forward)\nlon 0", "red"), ((1, 0, 0), "+x (right)\nlon +90°", "cyan"),
                            ((-1, 0, 0), "-x\nlon -90°", "cyan"), ((0, 0, -1), "-z (behind)\nlon ±180°, the seam", "orange"),
                            ((0, -1, 0.0001), "-y = up\nlat +90°", "lime"), ((0, 1, 0.0001), "+y = down\nlat -90°", "lime")]:
    u, v = ray_to_px(*ray)
    u = min(max(u, 1), W - 1)
    ax.plot(u, v, "o", color=color, ms=7, mec="black")
    ax.annotate(label, (u, v), xytext=(8, 10 if v > 40 else -28), textcoords="offset points", color=color,
                fontsize=9, fontweight="bold", bbox=dict(boxstyle="round", fc="black", alpha=0.6, lw=0))

# A yaw of +30 degrees turns the view right: the view's centre moves to lon +30.
u30, v30 = ray_to_px(np.sin(np.radians(30)), 0, np.cos(np.radians(30)))
u0, _ = ray_to_px(0, 0, 1)
ax.annotate("", (u30, v30 + 80), (u0, v30 + 80), arrowprops=dict(arrowstyle="->", color="white", lw=2))
ax.text((u0 + u30) / 2, v30 + 110, "--rotate 30,0,0\n(yaw right)", color="white", ha="center", va="top", fontsize=8)
pitch_u, pitch_v = ray_to_px(0, -np.sin(np.radians(30)), np.cos(np.radians(30)))
ax.annotate("", (pitch_u - 60, pitch_v), (pitch_u - 60, H / 2), arrowprops=dict(arrowstyle="->", color="white", lw=2))
ax.text(pitch_u - 70, (pitch_v + H / 2) / 2, "--rotate 0,30,0\n(pitch up)", color="white", ha="right", va="center", fontsize=8)

ax.set_xlim(-60, W + 10)
ax.set_ylim(H + 90, -10)
ax.set_xlabel("u (pixels; (0,0) is the top-left corner, pixel (i,j) is centred at (i+0.5, j+0.5))")
ax.set_title("Equirect convention: lon = (u − W/2)·2π/W, lat = (H/2 − v)·π/H, "
             "ray = (cos lat sin lon, −sin lat, cos lat cos lon)", fontsize=9)
ax.set_yticks([])
fig.tight_layout()
fig.savefig(os.path.join(here, "conventions.png"), dpi=100)

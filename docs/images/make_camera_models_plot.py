#!/usr/bin/python3
"""Plots image radius (px) against the angle from the optical axis for the camera presets.

Reads the presets from assets/cameras/*.yaml (their one source) and evaluates the projection
formulas of shaders/shared/camera_math.h. Writes docs/images/camera_models.png.

    /usr/bin/python3 docs/images/make_camera_models_plot.py

Needs Debian's python3-matplotlib and python3-numpy.
"""
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def read_preset(name):
    """The `key: value` lines of assets/cameras/<name>.yaml (flat, as the presets are)."""
    keys = {}
    with open(os.path.join(ROOT, "assets", "cameras", name + ".yaml")) as f:
        for line in f:
            line = line.split("#", 1)[0].strip()
            if ":" in line:
                k, v = (s.strip() for s in line.split(":", 1))
                try:
                    keys[k] = float(v)
                except ValueError:
                    keys[k] = v
    return keys


def pinhole_radius(c, theta):
    """u - cx = fx x / z for a ray at angle theta in the x-z plane; valid iff z > 0."""
    r = c["fx"] * np.tan(theta)
    return np.where(theta < math.pi / 2, r, np.nan)


def double_sphere_radius(c, theta):
    """Double Sphere (Usenko et al. 2018) for a unit ray at angle theta in the x-z plane."""
    xi, alpha = c["xi"], c["alpha"]
    x, z = np.sin(theta), np.cos(theta)
    zs = z + xi  # d1 = 1
    d2 = np.sqrt(x * x + zs * zs)
    s = alpha * d2 + (1 - alpha) * zs
    w1 = alpha / (1 - alpha) if alpha <= 0.5 else (1 - alpha) / alpha
    valid = (zs > -w1 * d2) & (s > 0)
    return np.where(valid, c["fx"] * x / np.where(valid, s, 1), np.nan)


def main():
    theta_deg = np.linspace(0, 100, 1001)
    theta = np.radians(theta_deg)
    fig, ax = plt.subplots(figsize=(7.2, 4.6), dpi=100)
    colors = {"pinhole": "#444444", "fisheye1": "#1f77b4", "fisheye2": "#2ca02c", "fisheye3": "#d62728"}
    for name, color in colors.items():
        c = read_preset(name)
        if c["model"] == "pinhole":
            r = pinhole_radius(c, theta)
            half_fov = math.degrees(math.atan(c["imgw"] / 2 / c["fx"]))  # horizontal
            label = "pinhole (fx = %g), 85° horizontal" % c["fx"]
        else:
            r = double_sphere_radius(c, theta)
            half_fov = c["fov"] / 2
            label = "%s DS (fx = %g, ξ = %g, α = %g), %g°" % (name, c["fx"], c["xi"], c["alpha"], c["fov"])
        inside = theta_deg <= half_fov + 1e-9
        ax.plot(theta_deg[inside], r[inside], color=color, lw=2, label=label)
        ax.plot(theta_deg[~inside], r[~inside], color=color, lw=1, ls=":")
        r_edge = c["imgw"] / 2
        ax.plot([half_fov], [r_edge], "o", color=color, ms=5)
    ax.axhline(640, color="#999999", lw=0.8, ls="--")
    ax.text(1, 648, "fisheye image half-width 640 px", color="#777777", fontsize=8, va="bottom")
    ax.axhline(960, color="#999999", lw=0.8, ls="--")
    ax.text(1, 968, "pinhole image half-width 960 px", color="#777777", fontsize=8, va="bottom")
    ax.set_xlim(0, 100)
    ax.set_ylim(0, 1200)
    ax.set_xlabel("angle from the optical axis θ (degrees)")
    ax.set_ylabel("image radius from the principal point (px)")
    ax.set_title("Camera presets: image radius vs ray angle (solid: inside the FoV, dot: FoV/2;\n"
                 "dotted: beyond it, masked by the fov limit; pinhole: past the horizontal FoV)", fontsize=9)
    ax.grid(True, color="#e5e5e5", lw=0.6)
    ax.legend(fontsize=8, loc="lower right", framealpha=0.95)
    fig.tight_layout()
    out = os.path.join(ROOT, "docs", "images", "camera_models.png")
    fig.savefig(out, dpi=100)
    print("wrote", out, os.path.getsize(out), "bytes")


if __name__ == "__main__":
    main()

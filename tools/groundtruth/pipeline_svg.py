#!/usr/bin/env python3
"""Draws docs/images/ground_truth_pipeline.svg: the ground-truth pipeline's stages (boxes), the
data between them (arrows) and where error enters (red notes). Plain SVG text, no dependencies:
  python3 tools/groundtruth/pipeline_svg.py docs/images/ground_truth_pipeline.svg
"""
import sys
from xml.sax.saxutils import escape

# (column, row, title, command, error that enters here or "")
STAGES = [
    (0, 0, "exact scene", "vircam synth --lidar vlp16", ""),
    (1, 0, "lidar scans", "rig: 360° camera + VLP-16", "range noise 3 cm, beams 2° apart,\nmotion distortion, occlusion"),
    (2, 0, "odometry guess", "random walk per scan", "drift (0.02 m, 0.2° per scan)"),
    (3, 0, "registration", "vircam register (ICP)", "ATE, RPE of the map trajectory"),
    (3, 1, "query alignment", "vircam register --map", "the queries' ICP error"),
    (2, 1, "TSDF mesh", "vircam fuse (voxel 5 cm)", "voxel, truncation; holes\nwhere no beam reached"),
    (1, 1, "reference depth", "vircam depth --scene mesh.ply", "mesh error, at the\nreconstructed poses"),
    (3, 2, "camera poses", "lidar poses ∘ extrinsic", "extrinsic off 0.5°, 2 cm"),
    (0, 2, "localize + eval", "vircam localize / eval", "the benchmark's accuracy moves"),
]
ARROWS = [((0, 0), (1, 0)), ((1, 0), (2, 0)), ((2, 0), (3, 0)), ((3, 0), (3, 1)), ((3, 0), (2, 1)),
          ((2, 1), (1, 1)), ((3, 1), (3, 2)), ((3, 2), (0, 2)), ((1, 1), (0, 2))]
BW, BH, GX, GY, X0, Y0 = 210, 62, 250, 150, 20, 20


def box_xy(c, r):
    return X0 + c * GX, Y0 + r * GY


def main(path):
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{X0 * 2 + 3 * GX + BW}" height="{Y0 * 2 + 2 * GY + BH + 40}" '
           'font-family="sans-serif" font-size="12">',
           '<defs><marker id="a" viewBox="0 0 10 10" refX="10" refY="5" markerWidth="7" markerHeight="7" orient="auto">'
           '<path d="M0,0 L10,5 L0,10 z" fill="#444"/></marker></defs>',
           '<rect width="100%" height="100%" fill="white"/>']
    for (c0, r0), (c1, r1) in ARROWS:
        x0, y0 = box_xy(c0, r0)
        x1, y1 = box_xy(c1, r1)
        if r0 == r1:
            a = (x0 + BW, y0 + BH / 2) if c1 > c0 else (x0, y0 + BH / 2)
            b = (x1, y1 + BH / 2) if c1 > c0 else (x1 + BW, y1 + BH / 2)
        elif c0 == c1:
            a, b = (x0 + BW / 2, y0 + BH), (x1 + BW / 2, y1)
        else:
            a = (x0 + (0 if c1 < c0 else BW), y0 + BH)
            b = (x1 + (BW if c1 < c0 else 0), y1 + BH / 3)
        out.append(f'<line x1="{a[0]:.0f}" y1="{a[1]:.0f}" x2="{b[0]:.0f}" y2="{b[1]:.0f}" stroke="#444" '
                   'stroke-width="1.5" marker-end="url(#a)"/>')
    for c, r, title, command, error in STAGES:
        x, y = box_xy(c, r)
        out.append(f'<rect x="{x}" y="{y}" width="{BW}" height="{BH}" rx="8" fill="#eef3fb" stroke="#3a6ea5"/>')
        out.append(f'<text x="{x + BW / 2}" y="{y + 22}" text-anchor="middle" font-weight="bold">{escape(title)}</text>')
        out.append(f'<text x="{x + BW / 2}" y="{y + 42}" text-anchor="middle" font-family="monospace" font-size="11">'
                   f'{escape(command)}</text>')
        for k, line in enumerate(error.split("\n") if error else []):
            out.append(f'<text x="{x + 4}" y="{y + BH + 15 + 13 * k}" fill="#c0392b" font-size="11">'
                       f'{escape(("+ " if k == 0 else "  ") + line)}</text>')
    out.append("</svg>")
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "docs/images/ground_truth_pipeline.svg")

#!/usr/bin/env python3
"""A simple global image descriptor, independent of vircam's own retrieval, written as hloc writes
its global descriptors (extract_features.py with a global configuration: group <image name>,
nested where the name has '/', with `global_descriptor` (D,) float32 and `image_size` (w, h)),
for `vircam retrieve --global-descriptors` (docs/localization.md, "A harder retrieval benchmark").

The descriptor: VLAD over dense grey patches in numpy, nothing learned elsewhere — 8 x 8 patches
every 4 pixels at three scales (the image, its half and its quarter: the query cameras' pixels
are smaller than the panoramas'), each mean-subtracted and L2-normalised (flat patches, such as a
VC1 sphere's empty part, skipped), residuals to a k-means codebook (`--clusters` words, learned
on the reference panoramas' patches from `--seed`), signed square root, intra-normalisation, L2.
Images are decoded with vircam's Python module (`vircam.read_image`), only to read the files.

  global_descriptors.py codebook OUT.npy IMAGE_DIR NAME... [--clusters 32] [--seed 0]
  global_descriptors.py describe CODEBOOK.npy IMAGE_DIR OUT.h5 NAME...
      NAME: image paths relative to IMAGE_DIR, as hloc names images it ran on that folder;
      NAME may be @FILE (one name a line).
"""
import argparse
import sys

import h5py
import numpy as np

import vircam  # PYTHONPATH=build/tools/python


def grey(path):
    im = np.asarray(vircam.read_image(path), dtype=np.float32)
    if im.ndim == 3:
        im = im[..., :3] @ np.array([0.2126, 0.7152, 0.0722], np.float32) if im.shape[2] >= 3 else im[..., 0]
    return im / 255.0


def patches(img):
    out = []
    level = img
    for _ in range(3):
        h, w = level.shape
        if h >= 8 and w >= 8:
            win = np.lib.stride_tricks.sliding_window_view(level, (8, 8))[::4, ::4].reshape(-1, 64)
            win = win - win.mean(axis=1, keepdims=True)
            norm = np.linalg.norm(win, axis=1)
            keep = norm > 0.05  # flat: no texture (or outside a VC1 sphere's mask)
            out.append(win[keep] / norm[keep, None])
        h2, w2 = level.shape[0] // 2 * 2, level.shape[1] // 2 * 2
        level = level[:h2, :w2].reshape(h2 // 2, 2, w2 // 2, 2).mean(axis=(1, 3))
    return np.concatenate(out) if out else np.zeros((0, 64), np.float32)


def kmeans(x, k, seed, iterations=20):
    rng = np.random.default_rng(seed)
    c = x[rng.choice(len(x), k, replace=False)]
    for _ in range(iterations):
        a = np.argmax(x @ c.T, axis=1)  # unit vectors: nearest = largest dot product
        for j in range(k):
            m = x[a == j]
            if len(m):
                c[j] = m.mean(axis=0)
        c /= np.maximum(np.linalg.norm(c, axis=1, keepdims=True), 1e-12)
    return c


def vlad(x, c):
    k, d = c.shape
    v = np.zeros((k, d), np.float64)
    if len(x):
        a = np.argmax(x @ c.T, axis=1)
        np.add.at(v, a, x - c[a])
    v = np.sign(v) * np.sqrt(np.abs(v))
    v /= np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-12)
    v = v.ravel()
    return (v / max(np.linalg.norm(v), 1e-12)).astype(np.float32)


def names_of(args):
    out = []
    for n in args:
        if n.startswith("@"):
            out += [l.strip() for l in open(n[1:]) if l.strip()]
        else:
            out.append(n)
    return out


def main():
    p = argparse.ArgumentParser()
    sub = p.add_subparsers(dest="cmd", required=True)
    cb = sub.add_parser("codebook")
    cb.add_argument("out")
    cb.add_argument("image_dir")
    cb.add_argument("names", nargs="+")
    cb.add_argument("--clusters", type=int, default=32)
    cb.add_argument("--seed", type=int, default=0)
    de = sub.add_parser("describe")
    de.add_argument("codebook")
    de.add_argument("image_dir")
    de.add_argument("out")
    de.add_argument("names", nargs="+")
    a = p.parse_args()
    names = names_of(a.names)
    if a.cmd == "codebook":
        rng = np.random.default_rng(a.seed)
        sample = []
        for n in names:
            x = patches(grey(f"{a.image_dir}/{n}"))
            sample.append(x[rng.choice(len(x), min(len(x), 2000), replace=False)])
        np.save(a.out, kmeans(np.concatenate(sample), a.clusters, a.seed))
        return 0
    c = np.load(a.codebook)
    with h5py.File(a.out, "w", libver="latest") as fd:
        for n in names:
            img = grey(f"{a.image_dir}/{n}")
            grp = fd.create_group(n)  # h5py makes the intermediate groups of a name with '/'
            grp.create_dataset("global_descriptor", data=vlad(patches(img), c))
            grp.create_dataset("image_size", data=np.array([img.shape[1], img.shape[0]]))
    return 0


if __name__ == "__main__":
    sys.exit(main())

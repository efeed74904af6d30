#!/usr/bin/env python3
"""Writes hloc's files the way hloc writes them, with h5py, for vircam's interop tests.

Independent of vircam's own code: each writer follows the hloc function named beside it
(cvg/Hierarchical-Localization; docs/formats.md lists them). Input is a JSON spec; positions in it
are in the COLMAP / vircam convention (pixel (i, j) covers [i, i+1) x [j, j+1), its centre at
i + 0.5), which is what hloc converts to and from.

  features SPEC OUT.h5 [--as-half] [--half-pixel-mistake]
      extract_features.py main(): a detector working on the image resized by 1/scale returns
      keypoints with pixel centres at integers (kp_resized = u / scale - 0.5); hloc rescales them
      with (kp + .5) * scales - .5 and stores, in group <name> (nested where the name has '/'):
      keypoints N x 2, descriptors D x N, scores N, image_size (w, h); float32 -> float16 with
      --as-half. --half-pixel-mistake stores u itself (the bug a test must catch).
  matches SPEC OUT.h5 [--old] [--reverse]
      match_features.py writer_fn(): group names_to_pair(q, r) (parsers.py; --old:
      names_to_pair_old), matches0 int16, matching_scores0 float16. --reverse stores the pair as
      (r, q), with matches0 over r's keypoints, as when hloc matched the other way round.
  global SPEC OUT.h5 [--as-half]
      extract_features.py main() with a global configuration (netvlad, openibl, eigenplaces):
      group <name> with global_descriptor (D,) and image_size.
  results SPEC OUT.txt [--basename]
      localize_sfm.py main(): `name qw qx qy qz tx ty tz` (cam_from_world); --basename writes
      q.split('/')[-1] as hloc does unless prepend_camera_name.
  hostile OUTDIR
      files a reader must refuse: keypoints N x 3, int descriptors, matches0 longer than the
      keypoints, a missing keypoints dataset, a group where keypoints belong.
"""
import json
import sys

import h5py
import numpy as np


def names_to_pair(name0, name1, separator="/"):  # hloc/utils/parsers.py
    return separator.join((name0.replace("/", "-"), name1.replace("/", "-")))


def names_to_pair_old(name0, name1):  # hloc/utils/parsers.py
    return names_to_pair(name0, name1, separator="_")


def write_group(fd, name, pred):
    if name in fd:
        del fd[name]
    grp = fd.create_group(name)  # h5py makes the intermediate groups of a name with '/'
    for k, v in pred.items():
        grp.create_dataset(k, data=v)


def features(spec, out, as_half, mistake):
    rng = np.random.default_rng(0)
    with h5py.File(out, "w", libver="latest") as fd:
        for name, im in spec["images"].items():
            u = np.array(im["keypoints"], np.float64).reshape(-1, 2)
            scale = float(im.get("scale", 1.0))
            w, h = im["image_size"]
            size = np.array([round(w / scale), round(h / scale)])  # the resized image the detector saw
            scales = (np.array([w, h]) / size).astype(np.float32)
            kp_resized = (u / scales[None] - 0.5).astype(np.float32)
            pred = {}
            if mistake:
                pred["keypoints"] = u.astype(np.float32)
            else:
                pred["keypoints"] = (kp_resized + 0.5) * scales[None] - 0.5
            d = rng.standard_normal((int(im.get("dim", 8)), len(u))).astype(np.float32)
            pred["descriptors"] = d / np.linalg.norm(d, axis=0, keepdims=True)
            pred["scores"] = np.ones(len(u), np.float32)
            pred["image_size"] = np.array([w, h])
            if as_half:
                for k in pred:
                    if pred[k].dtype == np.float32:
                        pred[k] = pred[k].astype(np.float16)
            write_group(fd, name, pred)


def matches(spec, out, old, reverse):
    key = names_to_pair_old if old else names_to_pair
    with h5py.File(out, "w", libver="latest") as fd:
        for p in spec["pairs"]:
            q, r, m0 = p["query"], p["reference"], np.array(p["matches0"], np.int64)
            if reverse:
                m1 = -np.ones(int(p["reference_keypoints"]), np.int64)
                valid = np.where(m0 >= 0)[0]
                m1[m0[valid]] = valid
                pair, m = key(r, q), m1
            else:
                pair, m = key(q, r), m0
            write_group(fd, pair, {"matches0": m.astype(np.int16),
                                   "matching_scores0": np.where(m >= 0, 0.9, 0).astype(np.float16)})


def global_descriptors(spec, out, as_half):
    with h5py.File(out, "w", libver="latest") as fd:
        for name, im in spec["images"].items():
            v = np.array(im["descriptor"], np.float32)
            pred = {"global_descriptor": v.astype(np.float16) if as_half else v,
                    "image_size": np.array(im.get("image_size", [64, 32]))}
            write_group(fd, name, pred)


def results(spec, out, basename):
    with open(out, "w") as f:
        for q, pose in spec["poses"].items():
            qvec = " ".join(map(str, pose["qvec"]))
            tvec = " ".join(map(str, pose["tvec"]))
            name = q.split("/")[-1] if basename else q
            f.write(f"{name} {qvec} {tvec}\n")


def hostile(outdir):
    def f(name):
        return h5py.File(f"{outdir}/{name}", "w", libver="latest")
    with f("keypoints_nx3.h5") as fd:
        write_group(fd, "a/img.png", {"keypoints": np.zeros((4, 3), np.float32)})
    with f("descriptors_int.h5") as fd:
        write_group(fd, "a/img.png", {"keypoints": np.zeros((4, 2), np.float32),
                                      "descriptors": np.zeros((8, 4), np.int32)})
    with f("keypoints_missing.h5") as fd:
        write_group(fd, "a/img.png", {"descriptors": np.zeros((8, 4), np.float32)})
    with f("keypoints_group.h5") as fd:
        fd.create_group("a/img.png/keypoints")
    with f("matches_long.h5") as fd:
        write_group(fd, names_to_pair("q/a.png", "m/r.png"), {"matches0": np.zeros(7, np.int16)})
    with f("matches_float.h5") as fd:
        write_group(fd, names_to_pair("q/a.png", "m/r.png"), {"matches0": np.zeros(4, np.float32)})
    with f("global_2d.h5") as fd:
        write_group(fd, "q/a.png", {"global_descriptor": np.zeros((2, 8), np.float32)})


def main(argv):
    cmd = argv[1]
    if cmd == "hostile":
        return hostile(argv[2])
    spec = json.load(open(argv[2]))
    out = argv[3]
    flags = set(argv[4:])
    if cmd == "features":
        features(spec, out, "--as-half" in flags, "--half-pixel-mistake" in flags)
    elif cmd == "matches":
        matches(spec, out, "--old" in flags, "--reverse" in flags)
    elif cmd == "global":
        global_descriptors(spec, out, "--as-half" in flags)
    elif cmd == "results":
        results(spec, out, "--basename" in flags)
    else:
        raise SystemExit(f"unknown command {cmd}")


if __name__ == "__main__":
    main(sys.argv)

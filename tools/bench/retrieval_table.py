#!/usr/bin/env python3
"""The table of tools/bench/retrieval_bench.sh, and its verdict by a rule fixed before the runs.

Metric: Recall@1 at 5 m (the top reference within 5 m of the query; `vircam eval --pairs
--retrieval-distance 5`), day and night together ("all"), per query camera and seed; Recall@5
is printed beside it. For each descriptor (built-in VLAD, imported) and camera:
  mean = the mean over the seeds, spread = max - min over the seeds.
Decision rule (written down before any run): mode A is better than mode B for a camera when
  mean(A) - mean(B) > max(spread(A), spread(B)),
worse by the same rule the other way, else "no difference". The paper's trend (VC2 > VC1 > plain)
holds for a camera when VC2 is better than VC1 and VC1 better than plain; it holds for the
descriptor when it holds for every pinhole and fisheye camera.

Usage: retrieval_table.py SEED_DIR...   (each with report-<desc>-<mode>/metrics.json)
"""
import json
import sys

CAMERAS = ["pinhole", "fisheye1", "fisheye2", "fisheye3"]
MODES = ["plain", "vc1", "vc2"]
DESCRIPTORS = [("vlad", "built-in VLAD"), ("imported", "imported (global_descriptors.py)")]


def recall(seed_dir, desc, mode, camera, k_index):
    m = json.load(open(f"{seed_dir}/report-{desc}-{mode}/metrics.json"))
    for g in m["groups"]:
        if g["camera"] == camera and g["time"] == "all":
            return 100 * g["retrieval"]["recall"][k_index]
    raise SystemExit(f"{seed_dir}: no {camera} group in report-{desc}-{mode}")


def better(a, b):  # a, b: lists over seeds
    ma, mb = sum(a) / len(a), sum(b) / len(b)
    spread = max(max(a) - min(a), max(b) - min(b))
    return 1 if ma - mb > spread else -1 if mb - ma > spread else 0


def main(dirs):
    print(f"{len(dirs)} seeds: " + ", ".join(dirs))
    for desc, title in DESCRIPTORS:
        print(f"\n{title}: Recall@1 at 5 m, % (mean over seeds [min, max]); Recall@5 mean\n")
        print("| camera | plain | VC1 | VC2 | VC1 vs plain | VC2 vs VC1 | VC2 > VC1 > plain | (VC2 vs plain) |")
        print("|---|---|---|---|---|---|---|---|")
        holds_all = True
        for cam in CAMERAS:
            r1 = {mode: [recall(d, desc, mode, cam, 0) for d in dirs] for mode in MODES}
            r5 = {mode: [recall(d, desc, mode, cam, 1) for d in dirs] for mode in MODES}
            cells = [f"{sum(r1[m]) / len(dirs):.1f} [{min(r1[m]):.0f}, {max(r1[m]):.0f}]; R@5 {sum(r5[m]) / len(dirs):.1f}"
                     for m in MODES]
            word = {1: "better", -1: "worse", 0: "no difference"}
            v1, v2 = better(r1["vc1"], r1["plain"]), better(r1["vc2"], r1["vc1"])
            holds = v1 == 1 and v2 == 1
            holds_all &= holds
            v3 = better(r1["vc2"], r1["plain"])  # by the same rule; not part of the verdict
            print(f"| {cam} | " + " | ".join(cells) + f" | {word[v1]} | {word[v2]} | {'yes' if holds else 'no'} | {word[v3]} |")
        print(f"\nThe paper's trend for every pinhole and fisheye camera ({title}): {'holds' if holds_all else 'does not hold'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

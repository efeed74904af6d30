#!/usr/bin/python3
"""Soak runs of the CLI (docs/reliability.md, "Soak"): a long `vircam crop` or `vircam depth` run on
small inputs, with the process's resident memory (VmRSS) and open file descriptors sampled every
second from /proc, beside the run's own progress (the frames or poses done, from its progress
lines). After the warm-up (by default until a quarter of the frames are done: planning, which
writes nothing, and the pipeline filling and the allocator reaching its working set, all lie
before it; --warmup S sets it in seconds instead) both must stay flat: RSS max - min under 5 % of the RSS max, and the open fds without a trend: their
least-squares line against the items done rises by less than 2 over the steady part (a pipeline
holds a varying few files open, so the count is not constant; a leak of one fd per 10 000 items
gains 3 over 30 000).
Writes a CSV of the samples and, if matplotlib is installed (Debian: python3-matplotlib), a PNG
plot; exits 1 if a series is not flat.

    tools/soak.py crop  --count 10000 --out docs/soak_crop.png
    tools/soak.py depth --count 1000  --out docs/soak_depth.png

The inputs are made here with the built vircam (--vircam, default build/tools/vircam): one tiny
`vircam synth` dataset (hall, 64 px wide); for crop, its first 360 frame hard-linked --count times
into one query sequence with one pinhole crop each; for depth, its mapping poses repeated into a
pose file of --count entries, rendered at --camera (default equirect:512x256).
"""
import argparse
import csv
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time


def make_dataset(vircam, work):
    ds = os.path.join(work, "ds")
    subprocess.run([vircam, "synth", "--scene", "hall", "--frames", "4", "--width", "64", "--cameras", "pinhole",
                    "--gltf", "--out", ds], check=True, stdout=subprocess.DEVNULL)
    return ds


def crop_command(vircam, ds, work, count):
    scene = os.path.join(work, "crop_scene")
    seq = os.path.join(scene, "query_360", "daytime_360_1")
    os.makedirs(os.path.join(seq, "image"))
    shutil.copytree(os.path.join(ds, "camera_config"), os.path.join(scene, "camera_config"))
    src_seq = os.path.join(ds, "query_360", "daytime_360_1")
    frame = os.path.join(src_seq, "image", sorted(os.listdir(os.path.join(src_seq, "image")))[0])
    with open(os.path.join(src_seq, "camera_pose.json")) as f:
        pose = next(iter(json.load(f).values()))
    with open(os.path.join(ds, "query_pinhole", "daytime_pinhole_1", "camera_pose.json")) as f:
        crop_pose = next(iter(json.load(f).values()))
    frames, crops = {}, {}
    for i in range(count):
        name = "%05d" % i
        os.link(frame, os.path.join(seq, "image", name + ".jpg"))
        frames[name + ".jpg"] = pose
        crops[name + "_0.jpg"] = crop_pose
    with open(os.path.join(seq, "camera_pose.json"), "w") as f:
        json.dump(frames, f)
    os.makedirs(os.path.join(scene, "query_pinhole", "daytime_pinhole_1"))
    with open(os.path.join(scene, "query_pinhole", "daytime_pinhole_1", "camera_pose.json"), "w") as f:
        json.dump(crops, f)
    return [vircam, "crop", scene, "--cameras", "pinhole"]


def depth_command(vircam, ds, work, count, camera):
    with open(os.path.join(ds, "mapping", "daytime_360_0", "camera_pose.json")) as f:
        poses = list(json.load(f).values())
    path = os.path.join(work, "poses.json")
    with open(path, "w") as f:
        json.dump({"%05d.jpg" % i: poses[i % len(poses)] for i in range(count)}, f)
    return [vircam, "depth", "--scene", os.path.join(ds, "scene", "hall.gltf"), "--camera", camera,
            "--poses", path, "--format", "360loc-json", "--out", os.path.join(work, "depth_out")]


PROGRESS = re.compile(r"(\d+)/(\d+) (?:frames|poses|items) \(")


def sample(pid):
    """(RSS in KiB, open fds) of a live process, or None once it is gone."""
    try:
        with open("/proc/%d/status" % pid) as f:
            rss = next(int(line.split()[1]) for line in f if line.startswith("VmRSS:"))
        return rss, len(os.listdir("/proc/%d/fd" % pid))
    except (OSError, StopIteration):
        return None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("command", choices=["crop", "depth"])
    ap.add_argument("--count", type=int, default=None, help="frames (crop, default 10000) or poses (depth, default 1000)")
    ap.add_argument("--out", required=True, help="the plot (PNG); the samples go beside it as .csv")
    ap.add_argument("--vircam", default="build/tools/vircam")
    ap.add_argument("--warmup", type=float, default=None,
                    help="seconds left out of the flatness check (default: until a quarter of the frames or poses are done)")
    ap.add_argument("--camera", default="equirect:512x256", help="depth's camera")
    ap.add_argument("--timeout", type=float, default=3600.0)
    ap.add_argument("--from-csv", action="store_true", help="no run: judge and plot the samples of an earlier one (OUT's .csv)")
    a = ap.parse_args()
    count = a.count or (10000 if a.command == "crop" else 1000)
    base = os.path.splitext(a.out)[0]
    if a.from_csv:
        with open(base + ".csv") as f:
            samples = [(float(r["seconds"]), int(r["rss_kib"]), int(r["fds"]), int(r.get("done") or 0)) for r in csv.DictReader(f)]
        return judge(a, count, samples, 0, samples[-1][0] if samples else 0, "")
    vircam = os.path.abspath(a.vircam)
    work = tempfile.mkdtemp(prefix="vircam_soak_")
    try:
        ds = make_dataset(vircam, work)
        cmd = crop_command(vircam, ds, work, count) if a.command == "crop" else depth_command(vircam, ds, work, count, a.camera)
        print("soak:", " ".join(cmd), flush=True)
        log = open(os.path.join(work, "log.txt"), "w")
        t0 = time.monotonic()
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
        samples = []  # (seconds, rss KiB, fds, items done)
        progress = open(os.path.join(work, "log.txt"))
        done, total, text = 0, 0, ""
        while proc.poll() is None:
            s = sample(proc.pid)
            text += progress.read()
            # the last progress line so far: "vircam crop: 2500/10000 frames (25%), ..."
            for m in PROGRESS.finditer(text):
                done, total = int(m.group(1)), int(m.group(2))
            text = text[-200:]
            if s:
                samples.append((time.monotonic() - t0, s[0], s[1], done))
            if time.monotonic() - t0 > a.timeout:
                proc.kill()
                break
            time.sleep(1.0)
        rc = proc.wait()
        wall = time.monotonic() - t0
        log.close()
        progress.close()
        with open(os.path.join(work, "log.txt")) as f:
            tail = f.read()[-400:]
    finally:
        shutil.rmtree(work, ignore_errors=True)
    with open(base + ".csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["seconds", "rss_kib", "fds", "done"])
        w.writerows((round(t, 2), r, n, d) for t, r, n, d in samples)
    return judge(a, count, samples, rc, wall, tail)


def judge(a, count, samples, rc, wall, tail):
    """Prints the figures, writes the plot; 0 if flat."""
    base = os.path.splitext(a.out)[0]
    if a.warmup is not None:
        warmup, rule = a.warmup, "--warmup"
    else:
        quarter = [s[0] for s in samples if 4 * s[3] >= count]
        warmup, rule = (quarter[0], "a quarter done") if quarter else (wall / 2, "half the run: no progress seen")
    steady = [s for s in samples if s[0] >= warmup]
    print("soak: %s of %d, exit %d, %.1f s wall, %d samples (%d after the %.0f s warm-up, %s)" %
          (a.command, count, rc, wall, len(samples), len(steady), warmup, rule))
    if rc != 0:
        print("soak: the run failed:\n" + tail)
        return 1
    if len(steady) < 2:
        print("soak: too few samples after the warm-up; raise --count")
        return 1
    rss = [s[1] for s in steady]
    fds = [s[2] for s in steady]
    drift = (max(rss) - min(rss)) / max(rss)
    print("soak: whole run RSS %d..%d KiB, fds %d..%d" %
          (min(s[1] for s in samples), max(s[1] for s in samples), min(s[2] for s in samples), max(s[2] for s in samples)))
    print("soak: RSS after warm-up %d..%d KiB, drift (max - min) / max = %.2f %%; fds %d..%d" %
          (min(rss), max(rss), 100 * drift, min(fds), max(fds)))
    # A leak grows with the work done: each series against the items done, least squares.
    def slope(col):
        pts = [(s[3], s[col]) for s in steady]
        mx = sum(p[0] for p in pts) / len(pts)
        my = sum(p[1] for p in pts) / len(pts)
        sxx = sum((p[0] - mx) ** 2 for p in pts)
        return sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx if sxx > 0 else 0.0
    items = steady[-1][3] - steady[0][3]
    fd_rise = slope(2) * items
    print("soak: against the items done after warm-up (%d..%d): RSS %+.1f KiB per 1000, fds %+.2f over the steady part" %
          (steady[0][3], steady[-1][3], 1000 * slope(1), fd_rise))
    flat = drift < 0.05 and fd_rise < 2
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(7, 3.2), dpi=100)
        t = [s[0] for s in samples]
        ax.plot(t, [s[1] / 1024 for s in samples], color="tab:blue")
        ax.set_xlabel("seconds")
        ax.set_ylabel("RSS (MiB)", color="tab:blue")
        ax.set_ylim(bottom=0)
        ax.axvline(warmup, color="gray", linestyle=":", linewidth=1)
        ax2 = ax.twinx()
        ax2.plot(t, [s[2] for s in samples], color="tab:orange")
        ax2.set_ylabel("open fds", color="tab:orange")
        ax2.set_ylim(bottom=0)
        ax.set_title("vircam %s, %d %s: RSS drift %.2f %% after %.0f s" %
                     (a.command, count, "frames" if a.command == "crop" else "poses", 100 * drift, warmup), fontsize=10)
        fig.tight_layout()
        fig.savefig(a.out)
        print("soak: plot", a.out)
    except ImportError:
        print("soak: no matplotlib (python3-matplotlib): samples in %s.csv only" % base)
    print("soak:", "flat" if flat else "NOT flat")
    return 0 if flat else 1


if __name__ == "__main__":
    sys.exit(main())

"""Views per second of the VC2 loader on the fly against reading the same views from JPEG files,
in one run (docs/apr.md).

    python3 examples/apr/bench_loader.py SCENE [--batches 20] [--size 64] [--frames-per-batch 8]

On the fly: vc2.VC2Views.batch (the references decoded once and kept on the device, each batch one
remap submission per camera), with the antialiased filter (the default) and bilinear; and the same
with the references uploaded with every submission (VC2Views(resident=False)). From JPEG:
the same batches (the bilinear ones) written by vc2.precompute, then read
back by vc2.PrecomputedViews (vircam.read_image, OpenImageIO) and by torchvision.io's JPEG decoder;
both give the same float tensors a training step takes.
"""
import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch
import torchvision

sys.path.insert(0, str(Path(__file__).resolve().parent))
from vc2 import Frames, PrecomputedViews, VC2Views, precompute  # noqa: E402


class TimedRemapper:
    """The loader's Remapper, counting the seconds spent in run(): the remap's share of a batch."""

    def __init__(self, remapper):
        self.remapper, self.seconds = remapper, 0.0

    def run(self, *args, **kwargs):
        t = time.perf_counter()
        out = self.remapper.run(*args, **kwargs)
        self.seconds += time.perf_counter() - t
        return out

    def __getattr__(self, name):
        return getattr(self.remapper, name)


def rate(fn, batches):
    views = 0
    t = time.perf_counter()
    for step in range(1, batches + 1):  # batch 0 is the warm-up (pipelines, first allocations)
        views += len(fn(step)["camera"])
    return views / (time.perf_counter() - t), views


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scene")
    p.add_argument("--batches", type=int, default=20)
    p.add_argument("--size", type=int, default=64)
    p.add_argument("--frames-per-batch", type=int, default=8)
    p.add_argument("--pano-width", type=int, default=256)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--device", default="")
    args = p.parse_args(argv)
    torch.set_num_threads(args.threads)
    t = time.perf_counter()
    frames = Frames(args.scene, pano_width=args.pano_width, gpu_device=args.device)
    print(f"{len(frames)} references decoded and kept at {args.pano_width} x {args.pano_width // 2} "
          f"in {time.perf_counter() - t:.2f} s")
    fly, remap_share = {}, {}
    timed = TimedRemapper(frames.remapper)
    frames.remapper = timed
    for resident in (False, True):  # the references uploaded with each submission, or once
        for interp in ("aa", "bilinear"):  # aa (the default) also builds each upload's mip pyramid
            views = VC2Views(frames, size=args.size, frames_per_batch=args.frames_per_batch, interp=interp, resident=resident)
            views.batch(0)
            timed.seconds = 0.0
            t = time.perf_counter()
            fly[interp, resident], n = rate(views.batch, args.batches)
            remap_share[interp, resident] = (timed.seconds / args.batches, (time.perf_counter() - t) / args.batches)
    with tempfile.TemporaryDirectory() as tmp:
        precompute(views, tmp, args.batches + 1)
        pre = PrecomputedViews(tmp)
        pre.batch(0)
        oiio, _ = rate(pre.batch, args.batches)

        def torchvision_batch(step):
            b = pre.batches[step]
            imgs = torch.stack([torchvision.io.read_image(str(Path(tmp) / f)) for f in b["files"]])
            return {"images": imgs.float().div_(255.0), "camera": b["camera"],
                    "cam_from_world": torch.tensor(b["cam_from_world"])}

        tv, _ = rate(torchvision_batch, args.batches)
        size_kb = np.mean([f.stat().st_size for f in Path(tmp).glob("*.jpg")]) / 1024
    print(f"{n} views of {args.size} x {args.size} ({args.frames_per_batch} frames x {len(views.cameras)} cameras a batch), "
          f"device {frames.remapper.gpu}")
    print("| loader | views/s | vs on the fly |")
    print("|---|---|---|")
    base = fly["aa", True]
    for resident in (True, False):
        where = "references on the device (the default)" if resident else "references uploaded with every submission"
        for interp in ("aa", "bilinear"):
            print(f"| VC2 on the fly, {where}, --interp {interp} | {fly[interp, resident]:.0f} | {fly[interp, resident] / base:.2f} |")
    print(f"| JPEG files, vircam.read_image (OpenImageIO) | {oiio:.0f} | {oiio / base:.2f} |")
    print(f"| JPEG files, torchvision.io.read_image | {tv:.0f} | {tv / base:.2f} |")
    print(f"(JPEG quality 95, {size_kb:.1f} KiB a view)")
    for (interp, resident), (remap_s, batch_s) in sorted(remap_share.items()):
        print(f"on the fly, {interp}, resident {resident}: {1e3 * remap_s:.1f} of {1e3 * batch_s:.1f} ms a batch in "
              f"Remapper.run ({len(views.cameras)} submissions)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

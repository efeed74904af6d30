"""Throughput of vircam.remap from Python against the C++ API on the same batch (docs/performance.md).

The batch: N random 8-bit RGB equirects (W x H) x K rotations to one output camera, one GPU
submission per call, masks on. C++: vircam_bench_batch (Remapper::Run with Images in, new Images
out). Python: vircam.remap(batch NxHxWx3, camera, rotate=Kx3) into new NumPy arrays. Both on the
default device. The calls alternate one by one, so the machine's other load falls on both alike; the medians
and their ratios are printed. "Python out=" writes into arrays reused across calls; "Python copied" is
the same with import_host_memory=False (the outputs copied out of device memory instead of written in
place by the kernel).

    /usr/bin/python3 tools/bench/python_remap_bench.py --cpp build/tools/bench/vircam_bench_batch [--quick]
(PYTHONPATH=build/tools/python.) --quick: a small batch, 2 calls (the ctest smoke run).
"""
import argparse
import re
import statistics
import subprocess
import sys
import time

import numpy as np

import vircam


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--cpp", required=True, help="the vircam_bench_batch executable")
    p.add_argument("--inputs", type=int, default=4)
    p.add_argument("--views", type=int, default=4)
    p.add_argument("--width", type=int, default=2048)
    p.add_argument("--height", type=int, default=1024)
    p.add_argument("--to", default="pinhole")
    p.add_argument("--calls", type=int, default=10, help="timed calls of each kind")
    p.add_argument("--quick", action="store_true")
    a = p.parse_args()
    if a.quick:  # the smoke run checks the plumbing, not the speed
        a.inputs, a.views, a.width, a.height, a.to, a.calls = 2, 2, 256, 128, "equirect:128x64", 2
    to = a.to

    rng = np.random.default_rng(1)
    batch = rng.integers(0, 256, (a.inputs, a.height, a.width, 3), dtype=np.uint8)
    ypr = np.array([[90.0 * k, 10, 0] for k in range(a.views)])
    remapper = vircam.Remapper()
    remapper.run(batch, to, rotate=ypr)  # warm-up: pipelines built
    copying = vircam.Remapper(remapper.gpu, import_host_memory=False)
    copying.run(batch, to, rotate=ypr)
    print(f"batch: {a.inputs} x {a.width}x{a.height} RGB8 -> {a.views} views of {vircam.Camera(to).describe()}; "
          f"device {remapper.gpu.name}")

    # The C++ side runs in its own process, one call per request, so the calls interleave one by one
    # (C++, Python new arrays, Python out= reused arrays, in turn) and the machine's other load
    # falls on all three alike.
    cpp = subprocess.Popen([a.cpp, "--inputs", str(a.inputs), "--views", str(a.views), "--width", str(a.width),
                            "--height", str(a.height), "--to", to, "--warmup", "1", "--serve"],
                           stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert cpp.stdout.readline().strip() == "ready"
    image, mask = remapper.run(batch, to, rotate=ypr)
    image2, mask2 = copying.run(batch, to, rotate=ypr)
    times = {"C++ API": [], "Python": [], "Python out=": [], "Python copied": []}
    for _ in range(a.calls):
        cpp.stdin.write("run\n")
        cpp.stdin.flush()
        times["C++ API"].append(float(cpp.stdout.readline()))
        t0 = time.perf_counter()
        fresh, fresh_mask = remapper.run(batch, to, rotate=ypr)
        times["Python"].append((time.perf_counter() - t0) * 1e3)
        del fresh, fresh_mask
        t0 = time.perf_counter()
        remapper.run(batch, to, rotate=ypr, out=image, mask_out=mask)
        times["Python out="].append((time.perf_counter() - t0) * 1e3)
        t0 = time.perf_counter()
        copying.run(batch, to, rotate=ypr, out=image2, mask_out=mask2)
        times["Python copied"].append((time.perf_counter() - t0) * 1e3)
    cpp.stdin.close()
    cpp.wait()
    assert image.shape[:2] == (a.inputs, a.views) and mask.shape[:2] == (a.inputs, a.views)
    assert np.array_equal(image, image2) and np.array_equal(mask, mask2), "in place and copied outputs differ"
    # run() calls: the warm-up, the first out= arrays, then two per round; an image and a mask per view each
    outputs = 2 * (2 + 2 * a.calls) * a.inputs * a.views
    print(f"outputs written in place: {remapper.outputs_written_in_place} of {outputs} "
          f"(the copying Remapper: {copying.outputs_written_in_place})")
    mpix = a.inputs * a.views * image.shape[2] * image.shape[3] / 1e6
    base = statistics.median(times["C++ API"])
    print(f"{len(times['C++ API'])} calls each, median per call:")
    for name, ms in times.items():
        m = statistics.median(ms)
        print(f"  {name:12s} {m:8.1f} ms  {mpix / m * 1e3:6.1f} Mpixel/s  ratio to C++ {m / base:.3f}")
    try:
        print("load:", open("/proc/loadavg").read().split()[:3])
    except OSError:
        pass


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Our semi-global matcher (`terralearn stereo`) beside OpenCV's StereoSGBM.

Runs both on the Middlebury 2014 Motorcycle pair as shipped by scikit-image
(Scharstein et al., GCPR 2014; left.png, right.png 741x500, disparity.npy with
inf = unknown), scores them the same way (terra_vision::stereo::eval), times
them on this machine and prints a markdown table. Also times both on the pair
resized to 640x480 (the rover's image size).

    pip install opencv-python-headless numpy
    cargo build --release -p terralearn
    python3 tools/stereo_vs_opencv.py [--data DIR] [--bin PATH] [--runs 7]

Scores over pixels with known (finite) truth: bad-1 / bad-2 = share whose
error exceeds 1 / 2 px, pixels without a predicted disparity counted as bad;
the same over predicted pixels only; mean absolute error over known,
predicted pixels; density = share of all pixels with a disparity.
"""

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def scores(pred, truth):
    """Same definitions as terra_vision::stereo::eval::DisparityScores."""
    known = np.isfinite(truth)
    have = np.isfinite(pred)
    kp = known & have
    err = np.abs(pred[kp] - truth[kp])
    missing = known.sum() - kp.sum()
    return {
        "bad1": ((err > 1).sum() + missing) / known.sum(),
        "bad2": ((err > 2).sum() + missing) / known.sum(),
        "bad1_valid": (err > 1).mean(),
        "bad2_valid": (err > 2).mean(),
        "mae_px": err.mean(),
        "density": have.mean(),
    }


def opencv_sgbm(gray_l, gray_r, mode, num_disp=64, block=5):
    cn = 1
    return cv2.StereoSGBM_create(
        minDisparity=0,
        numDisparities=num_disp,
        blockSize=block,
        P1=8 * cn * block * block,
        P2=32 * cn * block * block,
        disp12MaxDiff=1,
        preFilterCap=63,
        uniquenessRatio=10,
        speckleWindowSize=100,
        speckleRange=2,
        mode=mode,
    )


def run_opencv(gray_l, gray_r, mode, runs):
    matcher = opencv_sgbm(gray_l, gray_r, mode)
    times = []
    raw = None
    cpu0 = time.process_time()
    for _ in range(runs):
        t0 = time.perf_counter()
        raw = matcher.compute(gray_l, gray_r)
        times.append((time.perf_counter() - t0) * 1e3)
    cpu = (time.process_time() - cpu0) * 1e3 / runs
    disp = raw.astype(np.float32) / 16.0
    disp[raw < 0] = np.nan  # invalid = (minDisparity - 1) * 16
    return disp, statistics.median(times), cpu


def child_cpu_ms():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (r.ru_utime + r.ru_stime) * 1e3


def run_ours(binary, left, right, truth, paths, runs, workdir, extra=()):
    """(disparity, median match ms, CPU ms per match, scores the binary printed).

    CPU per match: the CPU time of a run with `--repeat runs + 1` minus that of
    `--repeat 1` (PNG decoding, writing), divided by `runs`."""
    cpu = []
    for repeat in (1, runs + 1):
        c0 = child_cpu_ms()
        disp, ms, reported = run_ours_once(binary, left, right, truth, paths, repeat, workdir, extra)
        cpu.append(child_cpu_ms() - c0)
    return disp, ms, (cpu[1] - cpu[0]) / runs, reported


def run_ours_once(binary, left, right, truth, paths, runs, workdir, extra):
    out = Path(workdir) / f"ours_{paths}.npy"
    cmd = [
        str(binary), "stereo", "--left", str(left), "--right", str(right),
        "--max-disparity", "64", "--paths", str(paths), "--out", str(out),
        "--repeat", str(runs), *extra,
    ]
    if truth is not None:
        cmd += ["--truth", str(truth)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{proc.stderr}")
    match_ms = float(proc.stderr.split("match_ms ")[1].split()[0])
    reported = json.loads(proc.stdout) if truth is not None else None
    return np.load(out), match_ms, reported


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", type=Path, default=ROOT.parent / "shared/data/middlebury-motorcycle")
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    ap.add_argument("--bin", type=Path, default=target / "release/terralearn")
    ap.add_argument("--runs", type=int, default=7)
    args = ap.parse_args()
    for f in ["left.png", "right.png", "disparity.npy"]:
        if not (args.data / f).exists():
            sys.exit(f"{args.data / f} not found (Middlebury 2014 Motorcycle, e.g. from scikit-image)")
    if not args.bin.exists():
        sys.exit(f"{args.bin} not found: cargo build --release -p terralearn")
    cv2.setNumThreads(2)

    gray_l = cv2.cvtColor(cv2.imread(str(args.data / "left.png")), cv2.COLOR_BGR2GRAY)
    gray_r = cv2.cvtColor(cv2.imread(str(args.data / "right.png")), cv2.COLOR_BGR2GRAY)
    truth = np.load(args.data / "disparity.npy").astype(np.float32)
    h, w = truth.shape

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, mode in [("OpenCV StereoSGBM, MODE_SGBM (5 paths)", cv2.STEREO_SGBM_MODE_SGBM),
                           ("OpenCV StereoSGBM, MODE_HH (8 paths)", cv2.STEREO_SGBM_MODE_HH)]:
            disp, ms, cpu = run_opencv(gray_l, gray_r, mode, args.runs)
            rows.append((name, scores(disp, truth), ms, cpu))
        for paths, extra, note in [(8, (), ""), (4, (), ""),
                                   (8, ("--p2-edge-gray", "16"), ", P2 edge-adapted (g = 16, not the default)")]:
            disp, ms, cpu, reported = run_ours(args.bin, args.data / "left.png",
                                                args.data / "right.png",
                                                args.data / "disparity.npy", paths, args.runs, tmp,
                                                extra)
            s = scores(disp, truth)
            # Our own scores (Rust) must agree with this script's.
            for k in ("bad1", "bad2", "mae_px", "density"):
                assert abs(s[k] - reported[k]) < 1e-6, (k, s[k], reported[k])
            rows.append((f"terralearn stereo, {paths} paths{note}", s, ms, cpu))

        # Timing at the rover's 640x480.
        small_l = cv2.resize(gray_l, (640, 480), interpolation=cv2.INTER_AREA)
        small_r = cv2.resize(gray_r, (640, 480), interpolation=cv2.INTER_AREA)
        pl, pr = Path(tmp) / "l640.png", Path(tmp) / "r640.png"
        cv2.imwrite(str(pl), small_l)
        cv2.imwrite(str(pr), small_r)
        t640 = []
        for name, mode in [("OpenCV MODE_SGBM", cv2.STEREO_SGBM_MODE_SGBM),
                           ("OpenCV MODE_HH", cv2.STEREO_SGBM_MODE_HH)]:
            t640.append((name, *run_opencv(small_l, small_r, mode, args.runs)[1:]))
        for paths in (8, 4):
            t640.append((f"ours, {paths} paths", *run_ours(args.bin, pl, pr, None, paths, args.runs, tmp)[1:3]))

    print(f"Middlebury 2014 Motorcycle (scikit-image copy), {w}x{h} px, "
          f"{np.isfinite(truth).mean():.1%} of pixels with known disparity; 64 disparities; "
          f"gray input; {os.cpu_count()} CPUs, OpenCV {cv2.__version__} with 2 threads; "
          f"times are medians of {args.runs} runs; load average before: "
          f"{os.getloadavg()[0]:.2f}.\n")
    print("| matcher | bad-1 | bad-2 | bad-1 (valid only) | bad-2 (valid only) | MAE px | density | match ms | CPU ms |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, s, ms, cpu in rows:
        print(f"| {name} | {s['bad1']:.1%} | {s['bad2']:.1%} | {s['bad1_valid']:.1%} | "
              f"{s['bad2_valid']:.1%} | {s['mae_px']:.2f} | {s['density']:.1%} | {ms:.0f} | {cpu:.0f} |")
    print("\nbad-1 / bad-2 count pixels without a disparity as bad. 'match ms' is the matching "
          "alone (OpenCV: `compute`; ours: `match_pair` as `terralearn stereo --repeat` reports it, "
          "buffers kept between runs), no PNG decoding, median wall time; 'CPU ms' the CPU time "
          "per match over both threads (less sensitive to other jobs on the machine).\n")
    print("Same pair resized to 640x480 (INTER_AREA), 64 disparities, match time only:\n")
    print("| matcher | ms per pair (median wall) | CPU ms per pair |")
    print("|---|---|---|")
    for name, ms, cpu in t640:
        print(f"| {name} | {ms:.0f} | {cpu:.0f} |")
    print(f"\n{platform.platform()}")


if __name__ == "__main__":
    main()

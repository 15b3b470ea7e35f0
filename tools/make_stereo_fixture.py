#!/usr/bin/env python3
"""Write terra_vision's small real-image stereo fixture from the Middlebury
2014 Motorcycle pair (Scharstein et al., GCPR 2014; scikit-image's copy):
half size (2x2 box average, gray), a 256x192 crop, and the ground truth
halved and quantized to 1/4 px as an 8-bit gray PNG (value = 4 * disparity,
255 = unknown: any of the four full-size pixels unknown).

    python3 tools/make_stereo_fixture.py [--data DIR]
"""

import argparse
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "crates/terra_vision/tests/fixtures/middlebury-motorcycle-half"
# Crop of the half-size image (x0, y0, width, height): the motorcycle's
# front wheel, engine and the textured background behind it.
CROP = (60, 40, 256, 192)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", type=Path, default=ROOT.parent / "shared/data/middlebury-motorcycle")
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    x0, y0, w, h = CROP
    for name in ("left", "right"):
        rgb = cv2.imread(str(args.data / f"{name}.png"))
        gray = cv2.cvtColor(rgb, cv2.COLOR_BGR2GRAY).astype(np.float32)
        H, W = gray.shape
        half = gray[: H // 2 * 2, : W // 2 * 2].reshape(H // 2, 2, W // 2, 2).mean(axis=(1, 3))
        crop = np.round(half[y0 : y0 + h, x0 : x0 + w]).astype(np.uint8)
        cv2.imwrite(str(OUT / f"{name}.png"), crop, [cv2.IMWRITE_PNG_COMPRESSION, 9])
    truth = np.load(args.data / "disparity.npy").astype(np.float64)
    H, W = truth.shape
    blocks = truth[: H // 2 * 2, : W // 2 * 2].reshape(H // 2, 2, W // 2, 2)
    known = np.isfinite(blocks).all(axis=(1, 3))
    half = np.where(known, np.nan_to_num(blocks, posinf=0).mean(axis=(1, 3)) / 2.0, np.nan)
    crop = half[y0 : y0 + h, x0 : x0 + w]
    q = np.where(np.isfinite(crop), np.clip(np.round(crop * 4), 0, 254), 255).astype(np.uint8)
    cv2.imwrite(str(OUT / "disparity_x4.png"), q, [cv2.IMWRITE_PNG_COMPRESSION, 9])
    print(f"wrote {OUT}: {w}x{h}, max disparity {np.nanmax(crop):.1f} px, "
          f"{np.isfinite(crop).mean():.1%} known")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Time scipy/numpy on the work of `benches/vibration.rs`
`features_1593_segments_1_thread`: 558 log-PSD features of 1593 one-second
segments at 44.1 kHz, cycling through the same pool of 64 seeded AR(1)
noise segments (SplitMix64 + Box-Muller, mirrored from the Rust bench).

MATLAB's `pwelch(x, [], [], 2048)` (what the thesis ran) uses 8 Hamming
sub-windows of 9800 samples with 50 % overlap and *folds* each windowed
sub-window to the 2048-point FFT length. scipy.signal.welch cannot do
nfft < nperseg, so two stand-ins are timed:

  A. scipy.signal.welch(nperseg=9800, noverlap=4900, window='hamming',
     nfft=9800): the closest scipy call (a 9800-point FFT per sub-window:
     more FFT work, different bins), log of the bins up to 12 kHz.
  B. numpy, the same algorithm as ours: frame, window, fold to 2048,
     rfft(2048), average |X|^2, log, first 558 bins. Checked against
     the Rust features' definition (one-sided, scaled by 1/(fs * sum w^2)).

Both run vectorised over batches of 64 segments (one thread, numpy's
default BLAS/pocketfft; set OMP_NUM_THREADS=1 for a strict single thread).

    python3 welch_bench.py          # prints ms per 1593 segments for A and B
"""
import math
import time

import numpy as np
import scipy.signal

FS = 44100
SEG = 44100
POOL = 64
SEGMENTS = 1593
NFFT = 2048
NPERSEG = 9800
NOVERLAP = 4900
NFEAT = 558
MASK = (1 << 64) - 1


class SplitMix:
    def __init__(self, seed):
        self.s = seed

    def next_u64(self):
        self.s = (self.s + 0x9E3779B97F4A7C15) & MASK
        z = self.s
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
        return z ^ (z >> 31)

    def uniform(self):
        return (self.next_u64() >> 11) * (1.0 / 9007199254740992.0)

    def normal(self):
        u1 = self.uniform()
        u2 = self.uniform()
        return math.sqrt(-2.0 * math.log(1.0 - u1)) * math.cos(2.0 * math.pi * u2)


def make_pool():
    """Same values as the Rust pool (slow pure Python: ~2.8 M normals)."""
    rng = SplitMix(2009)
    pool = np.empty((POOL, SEG))
    for i in range(POOL):
        a = 0.3 + 0.6 * (i % 8) / 8.0
        e = np.array([0.1 * rng.normal() for _ in range(SEG)])
        pool[i] = scipy.signal.lfilter([1.0], [1.0, -a], e)
    return pool


def hamming(n):
    k = np.arange(n)
    return 0.54 - 0.46 * np.cos(2.0 * np.pi * k / (n - 1))


WIN = hamming(NPERSEG)
WIN_POWER = float(np.sum(WIN * WIN))
STEP = NPERSEG - NOVERLAP
COUNT = (SEG - NOVERLAP) // STEP  # 8
PAD = (-NPERSEG) % NFFT  # fold 9800 -> 5 x 2048 (zero padded)


def features_numpy(batch):
    """B: MATLAB pwelch with folding, vectorised over rows."""
    idx = np.arange(COUNT)[:, None] * STEP + np.arange(NPERSEG)[None, :]
    frames = batch[:, idx] * WIN  # (rows, 8, 9800)
    frames = np.pad(frames, ((0, 0), (0, 0), (0, PAD)))
    folded = frames.reshape(batch.shape[0], COUNT, -1, NFFT).sum(axis=2)
    spec = np.abs(np.fft.rfft(folded, axis=-1)) ** 2
    p = spec.mean(axis=1) / (FS * WIN_POWER)
    p[:, 1:-1] *= 2.0
    return np.log(np.maximum(p[:, :NFEAT], 1e-300))


def features_scipy(batch):
    """A: closest scipy.signal.welch call (no folding possible)."""
    _, p = scipy.signal.welch(batch, fs=FS, window="hamming", nperseg=NPERSEG,
                              noverlap=NOVERLAP, nfft=NPERSEG, detrend=False, axis=-1)
    keep = int(math.floor(NPERSEG * 12000 / FS)) + 1
    return np.log(np.maximum(p[:, :keep], 1e-300))


def run(f, pool):
    done = 0
    out = 0.0
    while done < SEGMENTS:
        n = min(POOL, SEGMENTS - done)
        out += float(f(pool[:n])[:, 1].sum())
        done += n
    return out


def best_of(f, pool, reps=5):
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        run(f, pool)
        times.append(time.perf_counter() - t0)
    return min(times), float(np.median(times))


def main():
    print("building the seeded pool (pure Python SplitMix, ~1 min)...", flush=True)
    pool = make_pool()
    fb = features_numpy(pool[:1])
    assert fb.shape == (1, NFEAT) and np.all(np.isfinite(fb))
    for name, f in [("A scipy.signal.welch nperseg=9800 nfft=9800", features_scipy),
                    ("B numpy fold-to-2048 (same algorithm as ours)", features_numpy)]:
        best, med = best_of(f, pool)
        print(f"{name}: {1000 * best:.0f} ms per {SEGMENTS} segments "
              f"(median {1000 * med:.0f} ms; {1e6 * best / SEGMENTS:.0f} us/segment)")


if __name__ == "__main__":
    main()

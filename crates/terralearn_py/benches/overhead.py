"""Overhead of the Python binding over the Rust functions (issue 18), on
the issue-3 benchmarks' inputs:

* decision values of the RBF C-SVC (a) of ``crates/terra_learn/benches/svm.rs``
  (2400 x 17, C = 1, gamma = 1, weight 0.05 on -1) for 100 000 points:
  compare with ``cargo bench -p terra_learn --bench svm -- decision_values_100k``;
* texture features of one 640x480 RGB frame: compare with
  ``cargo bench -p terra_vision --bench features -- texture_640x480``.

Build the wheel in release first (``maturin develop --release`` or
``pip install ./crates/terralearn_py``; the reference data set also needs
scipy, scikit-learn and libsvm-official); prints median and best of N
calls. Measured figures: ``crates/terralearn_py/BENCHMARKS.md``.
"""

import importlib.util
import pathlib
import statistics
import sys
import time

import numpy as np

import terralearn as tl

ROOT = pathlib.Path(__file__).resolve().parents[3]
spec = importlib.util.spec_from_file_location(
    "libsvm_bench", ROOT / "crates/terra_learn/benches/reference/libsvm_bench.py"
)
ref = importlib.util.module_from_spec(spec)
spec.loader.exec_module(ref)


def timed(f, repeats):
    f()  # warm up
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return statistics.median(times), min(times)


def report(name, result):
    med, best = result
    print(f"{name:58s} median {med * 1e3:8.2f} ms   best {best * 1e3:8.2f} ms")


def main(repeats):
    x, y, test = ref.novelty_data()
    model = tl._terralearn.SvmModel.fit(
        np.ascontiguousarray(x), y.astype(np.int32), kernel_name="rbf", gamma=1.0, c=1.0,
        class_weight=[(-1, 0.05)],
    )
    print(f"(a) {model}")
    test = np.ascontiguousarray(test)
    report("SvmModel.decision_values, 100k x 17", timed(lambda: model.decision_values(test), repeats))
    est = tl.SVC(C=1.0, gamma=1.0, class_weight={-1: 0.05}).fit(x, y)
    report("SVC.decision_function (sklearn layer), 100k x 17",
           timed(lambda: est.decision_function(test), repeats))

    # The terra_vision bench's frame: hash noise, channels in [0, 1].
    h, w = 480, 640
    idx = np.arange(h * w, dtype=np.uint64).reshape(h, w)
    with np.errstate(over="ignore"):
        def noise(k):
            v = idx * np.uint64(0x9E3779B97F4A7C15) + np.uint64(k) * np.uint64(0xD1B54A32D192ED03)
            return ((v >> np.uint64(40)).astype(np.float32)) / np.float32(1 << 24)
        rgb = np.ascontiguousarray(np.stack(
            [0.6 * noise(1) + 0.2, 0.5 * noise(2) + 0.2, 0.4 * noise(3)], axis=-1
        ).astype(np.float32))
    rgb8 = (rgb * 255).round().astype(np.uint8)
    report("texture_features, 640x480 float32 RGB", timed(lambda: tl.texture_features(rgb), repeats * 3))
    report("texture_features, 640x480 uint8 RGB", timed(lambda: tl.texture_features(rgb8), repeats * 3))
    report("color_features, 640x480 float32 RGB", timed(lambda: tl.color_features(rgb), repeats * 3))


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10)

#!/usr/bin/env python3
"""Time LIBSVM (libsvm-official) and scikit-learn on the data of benches/svm.rs.

The data are generated here with the same SplitMix64 + Box-Muller generator
as the Rust bench, so both sides see the same numbers (up to the last ulp
of log/cos). Usage:

    python3 crates/terra_learn/benches/reference/libsvm_bench.py [a] [b] [c]

Prints one line per measurement: the best of REPEATS runs, in seconds. The
slow one-row-at-a-time LIBSVM prediction loops run on the first 1/SCALE of
the test points and are scaled up by SCALE (they are linear in the number of
points), so that they too can be repeated.
"""
import math
import warnings
import sys
import time

import numpy as np
import scipy.sparse as sp
from libsvm import svmutil
from libsvm.svm import gen_svm_nodearray, libsvm as clib
from sklearn.svm import SVC

MASK = (1 << 64) - 1
REPEATS = 3
SCALE = 5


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


def novelty_rows(rng, n, known):
    x = np.zeros((n, 17))
    for i in range(n):
        like_known = known or rng.uniform() < 0.2
        for j in range(17):
            if like_known:
                x[i, j] = 0.55 + 0.1 * (j / 17.0) + 0.12 * rng.normal()
            else:
                x[i, j] = 0.5 + 0.25 * rng.normal()
    return x


def novelty_data():
    rng = SplitMix(1)
    known = novelty_rows(rng, 400, True)
    world = novelty_rows(rng, 2000, False)
    x = np.vstack([known, world])
    y = np.array([1] * 400 + [-1] * 2000)
    test = novelty_rows(rng, 100000, False)
    test[:25000] = novelty_rows(rng, 25000, True)
    return x, y, test


MEANS = [[0.2, 0.3, 0.5, 0.1], [0.5, 0.4, 0.3, 0.3], [0.4, 0.6, 0.2, 0.5]]


def color_rows(rng, n, c):
    x = np.zeros((n, 4))
    for i in range(n):
        for j in range(4):
            x[i, j] = MEANS[c][j] + 0.12 * rng.normal()
    return x


def color_data():
    rng = SplitMix(2)
    x = np.vstack([color_rows(rng, 400, c) for c in range(3)])
    y = np.repeat([1, 2, 3], 400)
    test = np.vstack([color_rows(rng, 100000, c) for c in range(3)])
    return x, y, test


def wide_data():
    rng = SplitMix(3)
    counts = [1289, 209, 95]
    x = np.zeros((sum(counts), 558))
    y = []
    row = 0
    for c, count in enumerate(counts):
        for _ in range(count):
            for j in range(558):
                shift = 2.0 * ((c + j) % 3) if j < 60 else 0.0
                x[row, j] = 20.0 + shift + 5.0 * rng.normal()
            y.append(c + 1)
            row += 1
    return x, np.array(y)


def best(f, repeats):
    times = []
    out = None
    for _ in range(repeats):
        t = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t)
    return min(times), out


def libsvm_decision_values_c_loop(model, nodes, n_dec):
    """svm_predict_values over pre-converted rows (excludes Python-side conversion)."""
    import ctypes
    dec = (ctypes.c_double * n_dec)()
    for xi in nodes:
        clib.svm_predict_values(model, xi, dec)


def report(name, seconds):
    print("%-55s %9.4f s" % (name, seconds), flush=True)


def bench_a():
    x, y, test = novelty_data()
    opts = "-s 0 -t 2 -c 1 -g 1 -w1 1 -w-1 0.05 -q"
    t, model = best(lambda: svmutil.svm_train(y, sp.csr_matrix(x), opts), REPEATS)
    report("(a) libsvm train 2400x17", t)
    print("    libsvm nSV = %d" % model.get_nr_sv())
    part = test[: len(test) // SCALE]
    nodes = [gen_svm_nodearray(list(r))[0] for r in part]
    t, _ = best(lambda: libsvm_decision_values_c_loop(model, nodes, 1), REPEATS)
    report("(a) libsvm svm_predict_values 100k (pre-converted rows)", SCALE * t)
    t, _ = best(lambda: svmutil.svm_predict(np.zeros(len(part)), sp.csr_matrix(part), model, "-q"), REPEATS)
    report("(a) libsvm svmutil.svm_predict 100k (end to end)", SCALE * t)
    clf = SVC(C=1.0, kernel="rbf", gamma=1.0, class_weight={1: 1.0, -1: 0.05})
    t, _ = best(lambda: clf.fit(x, y), REPEATS)
    report("(a) sklearn SVC.fit 2400x17", t)
    print("    sklearn nSV = %d" % clf.support_.size)
    t, _ = best(lambda: clf.decision_function(test), REPEATS)
    report("(a) sklearn SVC.decision_function 100k", t)


def bench_b():
    x, y, test = color_data()
    opts = "-s 0 -t 0 -c 10 -b 1 -q"
    t, model = best(lambda: svmutil.svm_train(y, sp.csr_matrix(x), opts), REPEATS)
    report("(b) libsvm train -b 1 3x400x4", t)
    print("    libsvm nSV = %d" % model.get_nr_sv())
    part = test[: len(test) // SCALE]
    t, _ = best(lambda: svmutil.svm_predict(np.zeros(len(part)), sp.csr_matrix(part), model, "-b 1 -q"), REPEATS)
    report("(b) libsvm svmutil.svm_predict -b 1 300k (end to end)", SCALE * t)
    nodes = [gen_svm_nodearray(list(r))[0] for r in part]
    import ctypes
    prob = (ctypes.c_double * 3)()

    def c_loop():
        for xi in nodes:
            clib.svm_predict_probability(model, xi, prob)

    t, _ = best(c_loop, REPEATS)
    report("(b) libsvm svm_predict_probability 300k (pre-converted)", SCALE * t)
    clf = SVC(C=10.0, kernel="linear", probability=True, random_state=0)
    t, _ = best(lambda: clf.fit(x, y), REPEATS)
    report("(b) sklearn SVC(probability=True).fit", t)
    t, _ = best(lambda: clf.predict_proba(test), REPEATS)
    report("(b) sklearn SVC.predict_proba 300k", t)


def bench_c():
    x, y = wide_data()
    opts = "-s 0 -t 2 -c 100 -g 5e-5 -b 1 -q"
    t, model = best(lambda: svmutil.svm_train(y, sp.csr_matrix(x), opts), REPEATS)
    report("(c) libsvm train -b 1 1593x558", t)
    print("    libsvm nSV = %d" % model.get_nr_sv())
    clf = SVC(C=100.0, kernel="rbf", gamma=5e-5, probability=True, random_state=0)
    t, _ = best(lambda: clf.fit(x, y), REPEATS)
    report("(c) sklearn SVC(probability=True).fit 1593x558", t)


if __name__ == "__main__":
    warnings.simplefilter("ignore", FutureWarning)  # SVC(probability=True) is deprecated in 1.9
    which = sys.argv[1:] or ["a", "b", "c"]
    import importlib.metadata as md
    print("numpy %s, libsvm-official %s, scikit-learn %s" % (np.__version__, md.version("libsvm-official"), md.version("scikit-learn")))
    for w in which:
        {"a": bench_a, "b": bench_b, "c": bench_c}[w]()

"""terralearn quickstart, notebook style: simulate a traverse, train a
vibration terrain classifier (thesis Ch. 2) and let the online learner
(Ch. 5) draw a terrain map with matplotlib.

    pip install ./crates/terralearn_py matplotlib
    python examples/python/quickstart.py [--distance-m 3] [--out quickstart.png]

Every random choice is seeded: the same command gives the same numbers.
"""

import argparse
import collections

import numpy as np

import terralearn as tl

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--distance-m", type=float, default=3.0, help="length of each traverse")
parser.add_argument("--out", default="quickstart.png", help="figure to write")
args = parser.parse_args()

# %% 1. Vibration features and their terrain, from a simulated beach traverse.
# The beach scenario drives over sand, rock and beach grass (App. B). The
# simulator's true wheel state gives each 1 s segment its terrain (for
# evaluation; the learner never sees it).
X, y = [], []
for seed in (1, 2):
    log = tl.simulate("beach", seed=seed, distance_m=args.distance_m)
    vib = log.streams()["vibration"]
    signal = vib["samples"].astype(np.float64) / 32768.0
    rate = vib["sample_rate_hz"]
    features = tl.vibration_features(signal[: len(signal) // rate * rate], rate_hz=rate)
    truth = log.true_wheel_state()
    t_truth = truth["t_s"] - vib["start_s"]
    for k, row in enumerate(features):
        inside = (t_truth >= k) & (t_truth < k + 1)
        names = [truth["terrain"][i] for i in np.flatnonzero(inside)]
        if names and names.count(names[0]) == len(names) and names[0] is not None:
            X.append(row)  # a segment on one terrain only
            y.append(names[0])
X, y = np.array(X), np.array(y)
print(f"{len(y)} one-terrain segments x {X.shape[1]} features:", dict(collections.Counter(y.tolist())))

# %% 2. A vibration classifier (2.1.2.2), scikit-learn style.
order = np.random.default_rng(0).permutation(len(y))
train, test = order[: len(y) * 2 // 3], order[len(y) * 2 // 3 :]
if len(set(y[train])) >= 2:
    mean, std = X[train].mean(axis=0), X[train].std(axis=0) + 1e-12
    clf = tl.SVC(C=10.0, kernel="rbf", gamma="scale", probability=True, random_state=0)
    clf.fit((X[train] - mean) / std, y[train])
    print(f"vibration SVM: held-out accuracy {clf.score((X[test] - mean) / std, y[test]):.2f}"
          f" on {len(test)} segments, classes {clf.classes_.tolist()}")
else:
    print("too few terrains on so short a traverse for a classifier; try --distance-m 6")

# %% 3. DP/W bounds from one torque and sinkage measurement (Ch. 4).
b = tl.dpw_bounds("bas", torque_nm=1.5, load_n=35.0, sinkage_m=0.01, slip=0.5)
print(f"BAS DP/W bounds: [{b.lower:.3f}, {b.upper:.3f}]")

# %% 4. The online learner (5.2) on a Mars traverse, and its map.
mars = tl.simulate("mars", seed=1, distance_m=args.distance_m)
learner = tl.Learner(mars, seed=1)
while learner.events_left:
    learner.step(500)  # stream the log's events in chunks
report = learner.report()
print(f"learner: {report['frames_mapped']} frames mapped, {report['patches_labelled']} patches"
      f" labelled, {report['retrains']} retrains")
layers = learner.map_layers()

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

fig, axes = plt.subplots(1, 3, figsize=(13, 4.5))
f0, r0 = layers["origin_index"]
n_f, n_r = layers["shape"]
cell = layers["cell_size_m"]
extent = [r0 * cell, (r0 + n_r) * cell, f0 * cell, (f0 + n_f) * cell]  # right, forward (m)
seen = layers["point_count"] > 0
codes = np.where(seen, layers["class_code"], np.nan)
im = axes[0].imshow(codes, origin="lower", extent=extent, cmap="viridis",
                    vmin=0, vmax=len(layers["letters"]) - 1)
cbar = fig.colorbar(im, ax=axes[0], ticks=range(len(layers["letters"])))
cbar.ax.set_yticklabels(list(layers["letters"]))
axes[0].set_title("class (A best traction … E, U unknown)")
im = axes[1].imshow(layers["dpw"], origin="lower", extent=extent, cmap="RdYlGn")
fig.colorbar(im, ax=axes[1]).set_label("DP/W")
axes[1].set_title("conservative DP/W (80 %)")
im = axes[2].imshow(np.where(seen, layers["p_unknown"], np.nan), origin="lower", extent=extent,
                    cmap="magma", vmin=0, vmax=1)
fig.colorbar(im, ax=axes[2]).set_label("P(Unknown)")
axes[2].set_title("P(Unknown)")
odo = mars.streams()["odometry"]["position_m"]
for ax in axes:
    ax.plot(odo[:, 1], odo[:, 0], "c-", lw=1.5)  # the rover's own pose estimate
    ax.set_xlabel("right (m)")
axes[0].set_ylabel("forward (m)")
fig.suptitle(f"terralearn map after {args.distance_m:g} m on simulated Mars (seed 1)")
fig.tight_layout()
fig.savefig(args.out, dpi=100)
print(f"map written to {args.out}")

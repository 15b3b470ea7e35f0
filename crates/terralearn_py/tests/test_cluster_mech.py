"""k-means, Gaussian mixtures and DP/W bounds."""

import json

import numpy as np
import pytest

import terralearn as tl


def _blobs(rng):
    centers = np.array([[0.0, 0.0], [5.0, 5.0], [0.0, 6.0]])
    X = np.concatenate([c + rng.normal(scale=0.5, size=(60, 2)) for c in centers])
    return X, np.repeat(np.arange(3), 60)


def test_kmeans_finds_the_blobs_and_is_seeded(rng):
    X, truth = _blobs(rng)
    km = tl.KMeans(n_clusters=3, n_init=10, random_state=0).fit(X)
    assert km.cluster_centers_.shape == (3, 2)
    # Each true blob maps to one cluster.
    for k in range(3):
        assert len(set(km.labels_[truth == k])) == 1
    np.testing.assert_array_equal(km.predict(X), km.labels_)
    d = km.transform(X)
    assert km.inertia_ == pytest.approx(float((d.min(axis=1) ** 2).sum()), rel=1e-9)
    sk = pytest.importorskip("sklearn.cluster")
    ref = sk.KMeans(n_clusters=3, n_init=10, random_state=0).fit(X)
    assert km.inertia_ == pytest.approx(ref.inertia_, rel=1e-9)
    again = tl.KMeans(n_clusters=3, n_init=10, random_state=0).fit(X)
    np.testing.assert_array_equal(again.cluster_centers_, km.cluster_centers_)
    with pytest.raises(tl.TerralearnError, match="k-means"):
        tl.KMeans(n_clusters=500).fit(X)


def test_gaussian_mixture_against_sklearn(rng):
    sk = pytest.importorskip("sklearn.mixture")
    X, truth = _blobs(rng)
    gm = tl.GaussianMixture(n_components=3, random_state=1).fit(X)
    ref = sk.GaussianMixture(n_components=3, random_state=1, n_init=3).fit(X)
    assert gm.converged_
    # Same optimum up to the order of components.
    assert gm.score(X) == pytest.approx(ref.score(X), rel=1e-4)
    np.testing.assert_allclose(np.sort(gm.weights_), np.sort(ref.weights_), atol=1e-3)
    p = gm.predict_proba(X)
    np.testing.assert_allclose(p.sum(axis=1), 1.0, atol=1e-12)
    for k in range(3):
        assert len(set(gm.predict(X)[truth == k])) == 1
    with pytest.raises(ValueError, match="X: has 1 features per row but the model uses 2"):
        gm.score_samples(X[:, :1].copy())


def test_dpw_bounds_match_cli(cli):
    m = dict(torque_nm=1.5, load_n=35.0, sinkage_m=0.01, slip=0.5)
    for model in ("cras", "bas"):
        ours = tl.dpw_bounds(model, **m)
        want = json.loads(cli("mech", "bounds", "--model", model, "--torque", 1.5, "--load", 35,
                              "--sinkage", 0.01, "--slip", 0.5, "--json"))
        assert ours.feasible == want["feasible"]
        assert ours.lower == want["lower"] and ours.upper == want["upper"]
        assert ours.lower_optimum == want["lower_optimum"]
    brs = dict(slip1=0.2, torque1_nm=1.0, slip2=0.5, torque2_nm=1.4, load_n=35.0,
               relative_sinkage_m=0.004)
    ours = tl.dpw_bounds("brs", **brs)
    want = json.loads(cli("mech", "bounds", "--model", "brs", "--slip1", 0.2, "--torque1", 1.0,
                          "--slip2", 0.5, "--torque2", 1.4, "--load", 35,
                          "--relative-sinkage", 0.004, "--json"))
    assert (ours.feasible, ours.lower, ours.upper) == (want["feasible"], want["lower"], want["upper"])


def test_dpw_bounds_result_and_errors():
    b = tl.dpw_bounds("bas", torque_nm=1.5, load_n=35.0, sinkage_m=0.01, slip=0.5, seed=3)
    assert b.feasible and b.lower <= b.upper
    assert set(b.lower_optimum["params"]) >= {"cohesion_pa", "friction_angle_rad", "n"}
    assert b["starts"] == 12
    with pytest.raises(ValueError, match="sinkage_m"):
        tl.dpw_bounds("bas", torque_nm=1.5, load_n=35.0, slip=0.5)
    with pytest.raises(ValueError, match="model"):
        tl.dpw_bounds("bekker", torque_nm=1.5)
    with pytest.raises(tl.TerralearnError, match="invalid BAS measurement"):
        tl.dpw_bounds("bas", torque_nm=1.5, load_n=-35.0, sinkage_m=0.01, slip=0.5)

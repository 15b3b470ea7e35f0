"""terralearn's SVC against scikit-learn's and the real LIBSVM.

scikit-learn's SVC runs its own copy of LIBSVM; terralearn trains on
libsvm-rs (a port of LIBSVM 3.x) with the same class grouping, so labels
and decision values agree to rounding. Probabilities depend on the random
5-fold split of Platt scaling, which differs between the two (terralearn's
folds are seeded by ``random_state``), so they are compared loosely with
scikit-learn and exactly (same model file) with libsvm-official, as the
Rust LIBSVM agreement tests do.
"""

import warnings

import numpy as np
import pytest

import terralearn as tl

sklearn = pytest.importorskip("sklearn")
from sklearn import datasets  # noqa: E402
from sklearn.base import clone  # noqa: E402
from sklearn.svm import SVC as SkSVC  # noqa: E402

#: Decision values agree to this relative tolerance (measured: ~1e-14).
REL_TOL = 1e-8
#: Decision values this close to 0 are ties: the label may differ.
TIE = 1e-8


def _standard(X):
    return (X - X.mean(axis=0)) / X.std(axis=0)


def _data(name):
    if name == "iris":
        X, y = datasets.load_iris(return_X_y=True)
    elif name == "wine":
        X, y = datasets.load_wine(return_X_y=True)
        X = _standard(X)
    else:
        X, y = datasets.load_breast_cancer(return_X_y=True)
        X = _standard(X)
        y = np.where(y == 1, 1, -1)
    # Shuffle so that classes do not arrive sorted (first appearance != sorted).
    order = np.random.default_rng(3).permutation(len(y))
    return np.ascontiguousarray(X[order]), y[order]


def _relative(a, b):
    return float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))))


def _sk(**params):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        return SkSVC(**params)


CASES = [
    ("iris", dict(kernel="rbf", C=1.0)),
    ("iris", dict(kernel="linear", C=10.0)),
    ("iris", dict(kernel="poly", C=1.0, degree=3, gamma=0.2, coef0=1.0)),
    ("wine", dict(kernel="rbf", C=3.0, gamma="auto")),
    ("breast", dict(kernel="rbf", C=1.0, gamma=0.05)),
    ("breast", dict(kernel="linear", C=0.1)),
    ("breast", dict(kernel="sigmoid", C=1.0, gamma=0.01, coef0=0.0)),
    ("wine", dict(kernel="rbf", C=1.0, class_weight={0: 2.0, 2: 0.5})),
    ("breast", dict(kernel="rbf", C=1.0, class_weight="balanced")),
]


@pytest.mark.parametrize("name,params", CASES, ids=[f"{n}-{p['kernel']}-{i}" for i, (n, p) in enumerate(CASES)])
@pytest.mark.parametrize("shape", ["ovr", "ovo"])
def test_labels_and_decision_values_match_sklearn(name, params, shape):
    X, y = _data(name)
    ours = tl.SVC(decision_function_shape=shape, **params).fit(X, y)
    theirs = _sk(decision_function_shape=shape, **params).fit(X, y)
    np.testing.assert_array_equal(ours.classes_, theirs.classes_)
    np.testing.assert_array_equal(ours.n_support_, theirs.n_support_)
    d_ours, d_theirs = ours.decision_function(X), theirs.decision_function(X)
    assert d_ours.shape == d_theirs.shape
    rel = _relative(d_ours, d_theirs)
    print(f"{name} {params} {shape}: max relative decision difference {rel:.1e}")
    assert rel < REL_TOL
    ovo = ours._fitted.ovo(X)
    tie = (np.abs(ovo) < TIE).any(axis=1)
    same = ours.predict(X) == theirs.predict(X)
    assert np.all(same | tie), f"labels differ on rows {np.flatnonzero(~(same | tie))}"


def test_string_labels_follow_sorted_classes():
    X, y = _data("iris")
    names = np.array(["sand", "rock", "beach_grass"])[y]
    ours = tl.SVC(kernel="linear").fit(X, names)
    theirs = _sk(kernel="linear").fit(X, names)
    assert list(ours.classes_) == ["beach_grass", "rock", "sand"]
    np.testing.assert_array_equal(ours.predict(X), theirs.predict(X))
    assert _relative(ours.decision_function(X), theirs.decision_function(X)) < REL_TOL
    assert ours.score(X, names) == pytest.approx(theirs.score(X, names))


@pytest.mark.parametrize("name", ["iris", "breast"])
def test_probabilities_close_to_sklearn(name):
    X, y = _data(name)
    ours = tl.SVC(probability=True, random_state=0).fit(X, y)
    theirs = _sk(probability=True, random_state=0).fit(X, y)
    p, q = ours.predict_proba(X), theirs.predict_proba(X)
    assert p.shape == q.shape
    np.testing.assert_allclose(p.sum(axis=1), 1.0, atol=1e-12)
    mean_abs = float(np.mean(np.abs(p - q)))
    print(f"{name}: mean |P ours - P sklearn| = {mean_abs:.4f} (different Platt folds)")
    assert mean_abs < 0.03
    assert np.mean(p.argmax(axis=1) == q.argmax(axis=1)) > 0.97
    again = tl.SVC(probability=True, random_state=0).fit(X, y).predict_proba(X)
    np.testing.assert_array_equal(p, again)


@pytest.mark.parametrize("name,options", [("iris", "-t 2 -g 0.25 -c 2"), ("breast", "-t 0 -c 0.5")])
def test_probabilities_and_decisions_match_libsvm_on_its_model(tmp_path, name, options):
    svmutil = pytest.importorskip("libsvm.svmutil")
    X, y = _data(name)
    model = svmutil.svm_train(y.astype(float).tolist(), X.tolist(), f"{options} -b 1 -q")
    path = str(tmp_path / "m.model")
    svmutil.svm_save_model(path, model)
    # LIBSVM writes support vectors with 8 significant digits: predict with
    # the model as read back, as terralearn does.
    model = svmutil.svm_load_model(path)
    labels = model.get_labels()
    plabels, _, probs = svmutil.svm_predict(y.tolist(), X.tolist(), model, "-b 1 -q")
    dlabels, _, decs = svmutil.svm_predict(y.tolist(), X.tolist(), model, "-q")
    est = tl.load_libsvm_model(path)
    assert sorted(labels) == list(est.classes_)
    # Raw model order: LIBSVM's.
    assert list(est.model.labels) == labels
    np.testing.assert_allclose(est.model.predict_proba(X), np.array(probs), rtol=0, atol=1e-9)
    rel = _relative(est.model.decision_values(X), np.array(decs))
    assert rel < 1e-9
    np.testing.assert_array_equal(est.model.predict(X), np.array(dlabels, dtype=int))
    # The sklearn-style view reorders columns to sorted classes.
    order = np.argsort(labels)
    np.testing.assert_allclose(est.predict_proba(X), np.array(probs)[:, order], atol=1e-9)


def test_save_load_roundtrip_and_cli(tmp_path, cli):
    X, y = _data("wine")
    est = tl.SVC(probability=True, random_state=5).fit(X, y)
    est.save(tmp_path / "wine.model")
    back = tl.load_libsvm_model(tmp_path / "wine.model")
    np.testing.assert_array_equal(back.decision_function(X), est.decision_function(X))
    np.testing.assert_array_equal(back.predict_proba(X), est.predict_proba(X))
    np.save(tmp_path / "x.npy", X)
    cli("svm", "predict", "--npy", "-q", tmp_path / "x.npy", tmp_path / "wine.model", tmp_path / "out.txt")
    cli_labels = np.loadtxt(tmp_path / "out.txt", dtype=int)
    np.testing.assert_array_equal(cli_labels, est.predict(X))


def test_one_class_matches_libsvm_and_sklearn(tmp_path):
    """One-class: as LIBSVM to rounding; scikit-learn's copy starts its
    solver from sample-weighted alphas, so it agrees to its tolerance only."""
    svmutil = pytest.importorskip("libsvm.svmutil")
    from sklearn.svm import OneClassSVM as SkOneClass

    X, _ = _data("iris")
    ours = tl.OneClassSVM(nu=0.2, gamma=0.3).fit(X)
    ones = [1.0] * len(X)
    lib = svmutil.svm_train(ones, X.tolist(), "-s 2 -t 2 -g 0.3 -n 0.2 -q")
    _, _, decs = svmutil.svm_predict(ones, X.tolist(), lib, "-q")
    assert _relative(ours.decision_function(X), np.array(decs)[:, 0]) < 1e-9
    theirs = SkOneClass(nu=0.2, gamma=0.3).fit(X)
    rel = _relative(ours.decision_function(X), theirs.decision_function(X))
    print(f"one-class vs sklearn: max relative decision difference {rel:.1e}")
    assert rel < 1e-2
    differ = ours.predict(X) != theirs.predict(X)
    assert np.all(np.abs(ours.decision_function(X)[differ]) < 1e-2)
    assert ours.offset_ == pytest.approx(-theirs.intercept_[0], rel=1e-2)


def test_params_follow_sklearn_conventions():
    est = tl.SVC(C=3.0, kernel="linear")
    assert est.get_params()["C"] == 3.0
    assert est.set_params(C=0.5) is est and est.C == 0.5
    twin = clone(est)
    assert twin is not est and twin.get_params() == est.get_params()
    with pytest.raises(ValueError, match="invalid parameter 'c'"):
        est.set_params(c=1.0)
    assert "SVC(C=0.5, kernel='linear'" in repr(est)


def test_bad_input_is_reported():
    X, y = _data("iris")
    est = tl.SVC()
    with pytest.raises(AttributeError, match="not fitted"):
        est.predict(X)
    with pytest.raises(ValueError, match=r"y: expected shape \(150,\)"):
        est.fit(X, y[:-1])
    with pytest.raises(ValueError, match="greater than one"):
        est.fit(X, np.zeros(150, int))
    bad = X.copy()
    bad[7, 2] = np.nan
    with pytest.raises(tl.TerralearnError, match="row 7 is NaN"):
        est.fit(bad, y)
    est.fit(X.astype(np.float32), y)  # converted like scikit-learn
    with pytest.raises(ValueError, match="X: has 3 features per row but the model uses 4"):
        est.predict(X[:, :3])
    with pytest.raises(AttributeError, match="probability=False"):
        est.predict_proba(X)
    with pytest.raises(ValueError, match="X: expected a 2-D array"):
        est.predict(X[0])
    with pytest.raises(ValueError, match="kernel"):
        tl.SVC(kernel="rbff").fit(X, y)
    # The raw model checks dtype and contiguity itself.
    with pytest.raises(TypeError, match="X: expected a 2-D float64"):
        est.model.decision_values(X.astype(np.float32))
    with pytest.raises(ValueError, match="C-contiguous"):
        est.model.decision_values(np.asfortranarray(X))
    with pytest.raises(tl.TerralearnError, match="reading LIBSVM model file"):
        tl.load_libsvm_model(__file__)

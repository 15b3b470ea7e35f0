"""Support vector machines with scikit-learn conventions over
``terra_learn::svm`` (LIBSVM-compatible; App. D)."""

import numpy as np

from . import _terralearn as _rs
from ._base import Estimator, as_features, seed_of

_KERNELS = ("linear", "poly", "rbf", "sigmoid")


def _gamma_value(gamma, X):
    if isinstance(gamma, str):
        if gamma == "scale":
            var = X.var()
            return 1.0 / (X.shape[1] * var) if var != 0 else 1.0
        if gamma == "auto":
            return 1.0 / X.shape[1]
        raise ValueError(f"gamma: expected 'scale', 'auto' or a float, got {gamma!r}")
    g = float(gamma)
    if not g > 0:
        raise ValueError(f"gamma: must be positive, got {gamma!r}")
    return g


def _ovr_decision_function(ovo, n_classes):
    """One-vs-rest scores from one-vs-one decision values (scikit-learn's
    ``decision_function_shape='ovr'``: votes plus a confidence below 1/3)."""
    n = ovo.shape[0]
    votes = np.zeros((n, n_classes))
    conf = np.zeros((n, n_classes))
    k = 0
    for i in range(n_classes):
        for j in range(i + 1, n_classes):
            conf[:, i] += ovo[:, k]
            conf[:, j] -= ovo[:, k]
            votes[ovo[:, k] >= 0, i] += 1
            votes[ovo[:, k] < 0, j] += 1
            k += 1
    return votes + conf / (3 * (np.abs(conf) + 1))


class _Fitted:
    """Maps between a model's class order and the sorted ``classes_``."""

    def __init__(self, model, classes, codes):
        self.model = model
        self.classes = classes
        self.codes = np.asarray(codes, dtype=np.int32)  # sorted, aligned with classes
        labels = list(model.labels)
        position = {c: i for i, c in enumerate(labels)}
        missing = [int(c) for c in self.codes if int(c) not in position]
        if missing:
            raise ValueError(f"the model has no class {missing}")
        self.perm = np.array([position[int(c)] for c in self.codes])
        k = len(labels)
        pair_column = {}
        col = 0
        for i in range(k):
            for j in range(i + 1, k):
                pair_column[(i, j)] = col
                col += 1
        cols, signs = [], []
        for a in range(len(self.codes)):
            for b in range(a + 1, len(self.codes)):
                ma, mb = self.perm[a], self.perm[b]
                cols.append(pair_column[(min(ma, mb), max(ma, mb))])
                signs.append(1.0 if ma < mb else -1.0)
        self.cols = np.array(cols, dtype=np.intp)
        self.signs = np.array(signs)

    def ovo(self, X):
        dec = self.model.decision_values(X)
        if len(self.cols) and (
            not np.array_equal(self.cols, np.arange(dec.shape[1])) or (self.signs < 0).any()
        ):
            dec = dec[:, self.cols] * self.signs
        return dec

    def labels(self, X):
        codes = self.model.predict(X)
        return self.classes[np.searchsorted(self.codes, codes)]

    def proba(self, X):
        p = self.model.predict_proba(X)
        return p if np.array_equal(self.perm, np.arange(len(self.perm))) else p[:, self.perm]


class SVC(Estimator):
    """C-support vector classification (one-vs-one), scikit-learn's
    ``sklearn.svm.SVC`` conventions, trained by terralearn's LIBSVM port.

    ``fit(X, y)``, ``predict``, ``decision_function`` (``'ovr'`` or
    ``'ovo'``; binary: positive means ``classes_[1]``), ``predict_proba``
    (``probability=True``: LIBSVM's Platt scaling with 5 seeded folds),
    ``score``, ``get_params`` / ``set_params``, ``save`` (a LIBSVM model
    file). Classes are ordered as ``np.unique(y)``; rows are grouped by
    class in that order before training, as scikit-learn's LIBSVM does.
    ``random_state`` seeds the probability folds (None: seed 42).
    Integer labels are kept in the saved model; other labels are saved as
    their index in ``classes_``.
    """

    _param_names = (
        "C", "kernel", "degree", "gamma", "coef0", "shrinking", "probability",
        "tol", "cache_size", "class_weight", "decision_function_shape", "random_state",
    )

    def __init__(self, C=1.0, kernel="rbf", degree=3, gamma="scale", coef0=0.0,
                 shrinking=True, probability=False, tol=1e-3, cache_size=200,
                 class_weight=None, decision_function_shape="ovr", random_state=None):
        self.C = C
        self.kernel = kernel
        self.degree = degree
        self.gamma = gamma
        self.coef0 = coef0
        self.shrinking = shrinking
        self.probability = probability
        self.tol = tol
        self.cache_size = cache_size
        self.class_weight = class_weight
        self.decision_function_shape = decision_function_shape
        self.random_state = random_state
        self._model = None

    def fit(self, X, y, sample_weight=None):
        """Train on ``X`` (n_samples, n_features) and labels ``y``."""
        if sample_weight is not None:
            raise NotImplementedError("sample_weight is not supported; use class_weight")
        if self.kernel not in _KERNELS:
            raise ValueError(f"kernel: expected one of {_KERNELS}, got {self.kernel!r}")
        if self.decision_function_shape not in ("ovr", "ovo"):
            raise ValueError("decision_function_shape: expected 'ovr' or 'ovo'")
        X = as_features(X)
        _rs.check_finite(X)  # rows named in the caller's order, before grouping
        y = np.asarray(y)
        if y.ndim != 1 or y.shape[0] != X.shape[0]:
            raise ValueError(f"y: expected shape ({X.shape[0]},), got {y.shape}")
        classes, y_index = np.unique(y, return_inverse=True)
        if len(classes) < 2:
            raise ValueError(f"y: the number of classes has to be greater than one; got {len(classes)}")
        integral = np.issubdtype(y.dtype, np.integer) and (
            classes.min() >= np.iinfo(np.int32).min and classes.max() <= np.iinfo(np.int32).max
        )
        codes = classes.astype(np.int32) if integral else np.arange(len(classes), dtype=np.int32)
        weights = self._class_weights(classes, codes, y_index)
        order = np.argsort(y_index, kind="stable")
        Xs = np.ascontiguousarray(X[order])
        ys = np.ascontiguousarray(codes[y_index[order]])
        self._gamma = _gamma_value(self.gamma, X)
        # LIBSVM trains a -1/+1 problem with +1 first whatever the data
        # order; scikit-learn keeps sorted order. Train on 0/1 and rename,
        # so the solver takes scikit-learn's path.
        swap = len(codes) == 2 and codes[0] == -1 and codes[1] == 1
        if swap:
            ys = np.ascontiguousarray((ys == 1).astype(np.int32))
            weights = [(0 if c == -1 else 1, w) for c, w in weights]
        model = _rs.SvmModel.fit(
            Xs, ys, kind="c_svc", kernel_name=self.kernel, gamma=self._gamma,
            degree=int(self.degree), coef0=float(self.coef0), c=float(self.C),
            tol=float(self.tol), cache_mb=float(self.cache_size),
            shrinking=bool(self.shrinking), probability=bool(self.probability),
            class_weight=weights, seed=seed_of(self.random_state),
        )
        if swap:
            model = model.relabel([-1, 1])
        self._set_model(model, classes, codes)
        return self

    def _class_weights(self, classes, codes, y_index):
        cw = self.class_weight
        if cw is None:
            return []
        if isinstance(cw, str):
            if cw != "balanced":
                raise ValueError(f"class_weight: expected a dict, 'balanced' or None, got {cw!r}")
            counts = np.bincount(y_index, minlength=len(classes))
            w = len(y_index) / (len(classes) * counts)
            return [(int(c), float(v)) for c, v in zip(codes, w)]
        out = []
        index = {c: i for i, c in enumerate(classes.tolist())}
        for label, w in cw.items():
            if label not in index:
                raise ValueError(f"class_weight: class {label!r} is not in y")
            out.append((int(codes[index[label]]), float(w)))
        return out

    def _set_model(self, model, classes, codes):
        self._model = model
        self._fitted = _Fitted(model, classes, codes)
        self.classes_ = classes
        self.n_features_in_ = model.n_features
        n_sv = np.asarray(model.n_sv_per_class, dtype=np.int32)
        self.n_support_ = n_sv[self._fitted.perm]
        self.support_vectors_ = model.support_vectors

    @property
    def model(self):
        """The underlying ``terralearn._terralearn.SvmModel``."""
        self._check_fitted()
        return self._model

    def decision_function(self, X):
        """Decision values: (n,) for two classes (positive: ``classes_[1]``),
        else (n, n_classes) ('ovr') or (n, n_classes*(n_classes-1)/2) ('ovo',
        pairs in ``classes_`` order, positive: the pair's first class)."""
        self._check_fitted()
        ovo = self._fitted.ovo(as_features(X))
        if len(self.classes_) == 2:
            return -ovo[:, 0]
        if self.decision_function_shape == "ovo":
            return ovo
        return _ovr_decision_function(ovo, len(self.classes_))

    def predict(self, X):
        """Labels by one-vs-one votes (LIBSVM's ``svm_predict``)."""
        self._check_fitted()
        return self._fitted.labels(as_features(X))

    def predict_proba(self, X):
        """Class probabilities (n, n_classes), columns in ``classes_`` order."""
        self._check_fitted()
        if not self._model.has_probability:
            raise AttributeError("predict_proba is not available when probability=False")
        return self._fitted.proba(as_features(X))

    def predict_log_proba(self, X):
        """``log(predict_proba(X))``."""
        return np.log(self.predict_proba(X))

    def score(self, X, y):
        """Mean accuracy of ``predict(X)`` against ``y``."""
        return float(np.mean(self.predict(X) == np.asarray(y)))

    def save(self, path):
        """Write a LIBSVM model file (``svm-predict``, ``terralearn svm predict``)."""
        self._check_fitted()
        self._model.save(str(path))


class OneClassSVM(Estimator):
    """One-class SVM (``sklearn.svm.OneClassSVM`` conventions): ``fit(X)``,
    ``decision_function`` (positive: inlier), ``predict`` (+1 / -1),
    ``score_samples``."""

    _param_names = ("kernel", "degree", "gamma", "coef0", "tol", "nu", "shrinking", "cache_size")

    def __init__(self, kernel="rbf", degree=3, gamma="scale", coef0=0.0, tol=1e-3,
                 nu=0.5, shrinking=True, cache_size=200):
        self.kernel = kernel
        self.degree = degree
        self.gamma = gamma
        self.coef0 = coef0
        self.tol = tol
        self.nu = nu
        self.shrinking = shrinking
        self.cache_size = cache_size
        self._model = None

    def fit(self, X, y=None):
        """Train on the rows of ``X`` (``y`` is ignored)."""
        if self.kernel not in _KERNELS:
            raise ValueError(f"kernel: expected one of {_KERNELS}, got {self.kernel!r}")
        X = as_features(X)
        self._gamma = _gamma_value(self.gamma, X)
        ones = np.ones(X.shape[0], dtype=np.int32)
        self._model = _rs.SvmModel.fit(
            X, ones, kind="one_class", kernel_name=self.kernel, gamma=self._gamma,
            degree=int(self.degree), coef0=float(self.coef0), nu=float(self.nu),
            tol=float(self.tol), cache_mb=float(self.cache_size), shrinking=bool(self.shrinking),
        )
        self.n_features_in_ = self._model.n_features
        self.offset_ = self._model.rho[0]
        return self

    def decision_function(self, X):
        """Signed distance to the boundary (positive: inlier)."""
        self._check_fitted()
        return self._model.decision_values(as_features(X))[:, 0]

    def score_samples(self, X):
        """``decision_function(X) + offset_``."""
        return self.decision_function(X) + self.offset_

    def predict(self, X):
        """+1 for inliers, -1 for outliers."""
        self._check_fitted()
        return self._model.predict(as_features(X))

    def save(self, path):
        """Write a LIBSVM model file."""
        self._check_fitted()
        self._model.save(str(path))


def load_libsvm_model(path):
    """Read a LIBSVM model file (LIBSVM's ``svm-train``, ``terralearn svm
    train``, :meth:`SVC.save`) as a fitted :class:`SVC` (C-SVC) or
    :class:`OneClassSVM`. Its constructor parameters are the defaults; the
    model file decides the kernel and coefficients."""
    model = _rs.SvmModel.load(str(path))
    if model.kind == "one_class":
        est = OneClassSVM()
        est._model = model
        est.n_features_in_ = model.n_features
        est.offset_ = model.rho[0]
        return est
    est = SVC(probability=model.has_probability)
    codes = np.array(sorted(model.labels), dtype=np.int32)
    est._set_model(model, codes.astype(np.int64), codes)
    return est

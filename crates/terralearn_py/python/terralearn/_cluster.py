"""k-means (Table 2-1) and Gaussian mixtures with scikit-learn conventions
over ``terra_learn::kmeans`` and ``terra_learn::mixture``."""

import numpy as np

from . import _terralearn as _rs
from ._base import Estimator, as_features, seed_of


class KMeans(Estimator):
    """k-means as Table 2-1 of the thesis (``n_init`` seeded replicates,
    the lowest within-cluster sum of squares kept); ``sklearn.cluster.KMeans``
    conventions: ``fit``, ``predict``, ``fit_predict``, ``transform``,
    ``cluster_centers_``, ``labels_``, ``inertia_``, ``n_iter_``."""

    _param_names = ("n_clusters", "max_iter", "n_init", "random_state")

    def __init__(self, n_clusters=8, max_iter=100, n_init=5, random_state=None):
        self.n_clusters = n_clusters
        self.max_iter = max_iter
        self.n_init = n_init
        self.random_state = random_state
        self._model = None

    def fit(self, X, y=None):
        """Cluster the rows of ``X``."""
        X = as_features(X)
        m = _rs.KMeansModel.fit(
            X, int(self.n_clusters), max_iterations=int(self.max_iter),
            replicates=int(self.n_init), seed=seed_of(self.random_state),
        )
        self._model = m
        self.cluster_centers_ = m.centers
        self.labels_ = m.assignments
        self.inertia_ = m.within_cluster_sum_of_squares
        self.n_iter_ = m.iterations
        self.n_features_in_ = X.shape[1]
        return self

    def transform(self, X):
        """Euclidean distances (n, n_clusters) to the centers."""
        self._check_fitted()
        return np.sqrt(self._model.squared_distances(as_features(X)))

    def predict(self, X):
        """Index of the nearest center of each row."""
        self._check_fitted()
        return np.argmin(self._model.squared_distances(as_features(X)), axis=1)

    def fit_predict(self, X, y=None):
        """``fit(X).labels_``."""
        return self.fit(X).labels_

    def score(self, X, y=None):
        """Minus the sum of squared distances to the nearest centers."""
        self._check_fitted()
        return -float(np.min(self._model.squared_distances(as_features(X)), axis=1).sum())


class GaussianMixture(Estimator):
    """Gaussian mixture with full covariances by EM (the distribution-model
    novelty baseline, 3.2.2.3.2); ``sklearn.mixture.GaussianMixture``
    conventions: ``fit``, ``predict``, ``predict_proba``, ``score_samples``,
    ``score``, ``weights_``, ``means_``, ``covariances_``, ``converged_``."""

    _param_names = ("n_components", "tol", "reg_covar", "max_iter", "n_init",
                    "init_params", "random_state")

    def __init__(self, n_components=1, tol=1e-3, reg_covar=1e-6, max_iter=100, n_init=3,
                 init_params="kmeans", random_state=None):
        self.n_components = n_components
        self.tol = tol
        self.reg_covar = reg_covar
        self.max_iter = max_iter
        self.n_init = n_init
        self.init_params = init_params
        self.random_state = random_state
        self._model = None

    def fit(self, X, y=None):
        """Fit the mixture to the rows of ``X``."""
        X = as_features(X)
        m = _rs.GaussianMixtureModel.fit(
            X, int(self.n_components), reg_covar=float(self.reg_covar), tol=float(self.tol),
            max_iterations=int(self.max_iter), n_init=int(self.n_init),
            init=str(self.init_params), seed=seed_of(self.random_state),
        )
        self._model = m
        self.weights_ = m.weights
        self.means_ = m.means
        self.covariances_ = m.covariances
        self.converged_ = m.converged
        self.n_iter_ = m.iterations
        self.lower_bound_ = m.mean_log_likelihood
        self.n_features_in_ = X.shape[1]
        return self

    def score_samples(self, X):
        """Log density of each row."""
        self._check_fitted()
        return self._model.log_density(as_features(X))

    def score(self, X, y=None):
        """Mean log density of the rows."""
        return float(np.mean(self.score_samples(X)))

    def predict_proba(self, X):
        """Responsibilities (n, n_components)."""
        self._check_fitted()
        return self._model.responsibilities(as_features(X))

    def predict(self, X):
        """Most responsible component of each row."""
        return np.argmax(self.predict_proba(X), axis=1)

    def fit_predict(self, X, y=None):
        """``fit(X).predict(X)``."""
        return self.fit(X).predict(X)

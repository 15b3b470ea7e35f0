"""Shared pieces of the scikit-learn-style estimators."""

import numpy as np

#: Seed used when ``random_state`` is None: every random choice is seeded,
#: so the same data and parameters give the same model (terra_learn's
#: ``svm::DEFAULT_SEED``).
DEFAULT_SEED = 42


def as_features(X, name="X"):
    """``X`` as a C-contiguous float64 (n_samples, n_features) array
    (no copy when it already is one), as scikit-learn's ``check_array``."""
    a = np.asarray(X)
    if a.dtype == object or not (np.issubdtype(a.dtype, np.number) or a.dtype == bool):
        raise TypeError(f"{name}: expected numbers, got an array of dtype {a.dtype}")
    if a.ndim != 2:
        raise ValueError(
            f"{name}: expected a 2-D array (n_samples, n_features), got shape {a.shape}"
        )
    return np.ascontiguousarray(a, dtype=np.float64)


def seed_of(random_state):
    """A u64 seed from ``random_state`` (None → :data:`DEFAULT_SEED`)."""
    if random_state is None:
        return DEFAULT_SEED
    if isinstance(random_state, (int, np.integer)) and not isinstance(random_state, bool):
        if random_state < 0:
            raise ValueError(f"random_state: must be >= 0, got {random_state}")
        return int(random_state)
    raise TypeError(
        f"random_state: expected an int seed or None, got {type(random_state).__name__}"
    )


class Estimator:
    """``get_params`` / ``set_params`` / ``repr`` over ``_param_names``."""

    _param_names = ()

    def get_params(self, deep=True):
        """The constructor parameters, as scikit-learn's ``get_params``."""
        return {k: getattr(self, k) for k in self._param_names}

    def set_params(self, **params):
        """Set constructor parameters (unknown names raise ``ValueError``)."""
        for k, v in params.items():
            if k not in self._param_names:
                raise ValueError(
                    f"invalid parameter {k!r} for {type(self).__name__}; "
                    f"valid: {', '.join(self._param_names)}"
                )
            setattr(self, k, v)
        return self

    def __repr__(self):
        args = ", ".join(f"{k}={getattr(self, k)!r}" for k in self._param_names)
        return f"{type(self).__name__}({args})"

    def _check_fitted(self):
        if getattr(self, "_model", None) is None:
            raise AttributeError(
                f"this {type(self).__name__} is not fitted yet; call fit first"
            )

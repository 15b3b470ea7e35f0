"""terralearn from Python: self-supervised terrain learning for rovers
(C. A. Brooks, MIT PhD thesis, 2009), NumPy in, NumPy out.

A thin layer over the Rust crates of terralearn (the extension module
``terralearn._terralearn``); the numbers are the ``terralearn`` CLI's.

* features: :func:`vibration_features`, :func:`torque_features`,
  :func:`color_features`, :func:`texture_features`, :func:`geometry_features`
* learning: :class:`SVC`, :class:`OneClassSVM`, :func:`load_libsvm_model`,
  :class:`KMeans`, :class:`GaussianMixture` (scikit-learn conventions)
* mechanics: :func:`dpw_bounds` → :class:`DpwBounds`
* logs: :func:`read_log`, :func:`simulate` → :class:`SensorLog`
* the learner: :class:`Learner` (streaming; ``map_layers()``, ``report()``)

Errors from the Rust core are :class:`TerralearnError` (a ``ValueError``)
with the Rust message; bad array arguments are ``TypeError`` (dtype,
dimensions) or ``ValueError`` (shape, contiguity) naming the argument.
Every random choice takes a seed (``random_state`` / ``seed``).
"""

from ._terralearn import SensorLog, TerralearnError, builtin_scenarios
from ._features import (
    color_features,
    geometry_features,
    texture_features,
    torque_features,
    vibration_features,
)
from ._svm import SVC, OneClassSVM, load_libsvm_model
from ._cluster import GaussianMixture, KMeans
from ._mech import DpwBounds, dpw_bounds
from ._log import read_log, simulate
from ._learner import Learner

__all__ = [
    "DpwBounds",
    "GaussianMixture",
    "KMeans",
    "Learner",
    "OneClassSVM",
    "SVC",
    "SensorLog",
    "TerralearnError",
    "builtin_scenarios",
    "color_features",
    "dpw_bounds",
    "geometry_features",
    "load_libsvm_model",
    "read_log",
    "simulate",
    "texture_features",
    "torque_features",
    "vibration_features",
]

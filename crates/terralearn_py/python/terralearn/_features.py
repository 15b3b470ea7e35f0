"""Feature extractors of Ch. 2 and 3.1.2.1 (``terralearn features``)."""

import warnings

from . import _terralearn as _rs


def _warn(messages, what):
    for m in messages:
        warnings.warn(f"{what}: {m}", RuntimeWarning, stacklevel=3)


def vibration_features(
    signal,
    rate_hz=44_100.0,
    segment_s=1.0,
    min_freq_hz=0.0,
    max_freq_hz=12_000.0,
    nfft=None,
    return_frequencies=False,
):
    """Log-PSD vibration features (2.1.2.1), one row per segment.

    ``signal``: 1-D float64/float32 (a continuous signal cut into
    ``segment_s`` segments; a trailing partial segment is dropped with a
    warning) or 2-D (one segment per row). Defaults are the thesis's
    (44.1 kHz, 1 s, nfft 2048, 0-12 kHz: 558 features), as ``terralearn
    features vibration``. Segments that cannot be used are skipped with a
    ``RuntimeWarning``. With ``return_frequencies`` also the feature
    frequencies in Hz.
    """
    features, freqs, skipped = _rs.vibration_features(
        signal, rate_hz, segment_s, min_freq_hz, max_freq_hz, nfft
    )
    _warn(skipped, "vibration_features")
    return (features, freqs) if return_frequencies else features


def torque_features(t_s, torque_nm, states):
    """Torque features (2.2.2.2) ``[mean, std, max, min, range]`` N m over
    the second half of each high-slip state.

    ``t_s``, ``torque_nm``: 1-D float64 of one length; ``states``: (k, 2)
    float64 rows ``[t_start_s, t_end_s]``. States without enough samples
    are skipped with a ``RuntimeWarning``; returns (n, 5) float64.
    """
    features, skipped = _rs.torque_features(t_s, torque_nm, states)
    _warn(skipped, "torque_features")
    return features


def color_features(rgb):
    """Color features (3.1.2.1.1) ``[sin(hue), cos(hue), saturation,
    value]`` per pixel of ``rgb`` (H, W, 3) uint8, or float in [0, 1];
    returns (H, W, 4) float32."""
    return _rs.color_features(rgb)


def texture_features(image):
    """Wavelet texture features (eqs. 3-1 to 3-21) ``[fh3, fd3, fv3, fh2,
    fd2, fv2, fh1, fd1, fv1]`` per pixel of ``image`` (H, W, 3) RGB or
    (H, W) gray (uint8, or float in [0, 1]); returns (H, W, 9) float32."""
    return _rs.texture_features(image)


def geometry_features(points, per_patch=False):
    """Geometry features (eqs. 3-22 to 3-27) of ``points`` (N, 3) float,
    world frame ``[forward, right, down]`` m.

    Returns ``[slope_rad, plane_residual_m2, height_variance_m2,
    height_range_m]``, or with ``per_patch`` one row per 20 cm patch:
    ``[forward_index, right_index, point_count, has_geometry, slope_rad,
    residual_m2, height_variance_m2, height_range_m]`` (non-finite points
    dropped with a ``RuntimeWarning``).
    """
    out, dropped = _rs.geometry_features(points, per_patch)
    if dropped:
        _warn([f"dropped {dropped} points with NaN or infinite coordinates"], "geometry_features")
    return out

"""Sensor logs as NumPy arrays (``terra_log``, ``terra_sim``)."""

from . import _terralearn as _rs


def read_log(path, load_vibration=True):
    """Read the sensor log in folder ``path`` (never its ``truth/``).

    Returns a :class:`SensorLog`: ``log.streams()`` is ``{stream: {column:
    array}}`` (times ``t_s`` in seconds, SI units in the names),
    ``log.stereo_frame(k)`` reads frame ``k``'s pixels, ``log.manifest_json()``.
    """
    return _rs.read_log(str(path), load_vibration=load_vibration)


def simulate(scenario="mars", seed=1, distance_m=None):
    """Simulate ``scenario`` (``"beach"``, ``"testbed"``, ``"mars"`` or a
    scenario TOML file) with ``seed`` in memory; ``distance_m`` shortens the
    traverse. Returns a :class:`SensorLog` whose stereo frames are rendered
    on request. Same scenario and seed, same log."""
    return _rs.simulate(str(scenario), int(seed), distance_m=distance_m)

"""The online learner of Ch. 5 as a streaming object."""

import json

from . import _terralearn as _rs


def _report(text):
    """A frame report as a flat dict: ``outcome`` is ``"mapped"``,
    ``"dropped"`` (with ``kind``, ``message``), ``"no_pose"``,
    ``"no_valid_range"`` or ``"invalid"`` (with ``message``)."""
    r = json.loads(text)
    outcome = r.get("outcome")
    if isinstance(outcome, dict):
        r.update({k: v for k, v in outcome.items() if k != "outcome"})
        r["outcome"] = outcome.get("outcome")
    return r


class Learner:
    """The 5.2 terrain learner (traction classes A-E from DP/W bounds,
    visual classifier with novelty, conservative DP/W map) for the rover of
    ``log`` (a :class:`SensorLog` from :func:`read_log` or :func:`simulate`).

    Feed it yourself (``on_odometry``, ``on_proprio``, ``on_stereo_frame``)
    or step it through the log's own events (``step(n)``, ``run()``) as
    ``terralearn run`` does; ``map_layers()`` and ``report()`` at any time.
    ``seed`` seeds every random choice.
    """

    def __init__(self, log, seed=1, reclassify="memory"):
        self._rs = _rs.Learner(log, seed=int(seed), reclassify=reclassify)

    @property
    def events_left(self):
        """Events of the log not fed yet."""
        return self._rs.events_left

    def step(self, n=1):
        """Feed the next ``n`` events of the log; returns the frame reports
        (dicts) of the stereo frames among them."""
        return [_report(r) for r in self._rs.step(n)]

    def run(self):
        """Feed every remaining event of the log (labels still under the
        wheel are committed at the end); returns the frame reports."""
        return [_report(r) for r in self._rs.step(None)]

    def on_odometry(self, t_s, position_m, yaw_rad, roll_rad=0.0, pitch_rad=0.0):
        """A pose estimate: ``position_m`` ``[forward, right, down]`` m (world)."""
        self._rs.on_odometry(float(t_s), [float(v) for v in position_m], float(yaw_rad),
                             roll_rad=float(roll_rad), pitch_rad=float(pitch_rad))

    def on_proprio(self, start_s, end_s, traction_class, dpw_lower=None, dpw_upper=None):
        """A traction label ``"A"``..``"E"`` for the right-front wheel over
        ``[start_s, end_s]`` (with its DP/W bounds if known)."""
        self._rs.on_proprio(float(start_s), float(end_s), str(traction_class),
                            dpw_lower=dpw_lower, dpw_upper=dpw_upper)

    def on_stereo_frame(self, t_s, left_rgb, points_in_camera_m):
        """One stereo frame of the log's camera: ``left_rgb`` (H, W, 3)
        uint8, ``points_in_camera_m`` (H, W, 3) float32 (NaN = no range).
        Returns the frame report (dict)."""
        return _report(self._rs.on_stereo_frame(float(t_s), left_rgb, points_in_camera_m))

    def flush_labels(self, t_s):
        """Commit labelled patches still waiting for the wheel to leave."""
        self._rs.flush_labels(float(t_s))

    def map_layers(self):
        """The map: dict of 2-D arrays (forward cells x right cells) —
        ``class_code``, ``predicted_code``, ``conservative_dpw``, ``dpw``,
        ``p_unknown``, ``height_m``, ``touched``, ... — and its geometry
        (``origin_index``, ``cell_size_m``, ``shape``, ``letters``);
        ``None`` before anything was mapped."""
        return self._rs.map_layers()

    def report(self):
        """What the learner did and skipped (dict)."""
        return json.loads(self._rs.report())

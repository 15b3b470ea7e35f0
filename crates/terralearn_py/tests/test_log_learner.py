"""Sensor logs, the simulator and the streaming learner."""

import numpy as np
import pytest

import terralearn as tl


def test_simulated_streams_are_arrays(mars_log):
    s = mars_log.streams()
    assert {"vibration", "torque", "odometry", "sinkage_abs", "stereo_frames"} <= set(s)
    tor = s["torque"]
    assert tor["t_s"].shape == tor["torque_nm"].shape and np.all(np.diff(tor["t_s"]) > 0)
    odo = s["odometry"]
    assert odo["position_m"].shape == (odo["t_s"].size, 3)
    assert s["vibration"]["samples"].dtype == np.int16
    assert s["vibration"]["sample_rate_hz"] == 44_100
    assert len(s["stereo_frames"]["t_s"]) == mars_log.n_stereo_frames > 0
    truth = mars_log.true_wheel_state()
    assert truth["t_s"].size == len(truth["terrain"]) > 0


def test_simulation_is_seeded(mars_log):
    again = tl.simulate("mars", seed=1, distance_m=0.5)
    other = tl.simulate("mars", seed=2, distance_m=0.5)
    a, b, c = (x.streams()["torque"]["torque_nm"] for x in (mars_log, again, other))
    np.testing.assert_array_equal(a, b)
    assert a.shape != c.shape or not np.array_equal(a, c)


def test_read_log_matches_the_cli_simulation(tmp_path, cli, mars_log):
    cli("simulate", "--scenario", "mars", "--seed", 1, "--distance-m", 0.5,
        "--no-cameras", "--out", tmp_path / "log")
    log = tl.read_log(tmp_path / "log")
    assert log.path is not None and log.true_wheel_state() is None
    ours, disk = mars_log.streams(), log.streams()
    for stream, column in [("torque", "torque_nm"), ("odometry", "position_m"), ("torque", "t_s")]:
        np.testing.assert_array_equal(ours[stream][column], disk[stream][column])
    np.testing.assert_array_equal(ours["vibration"]["samples"], disk["vibration"]["samples"])
    lazy = tl.read_log(tmp_path / "log", load_vibration=False).streams()
    np.testing.assert_array_equal(lazy["vibration"]["samples"], disk["vibration"]["samples"])


def test_read_log_errors_name_the_folder(tmp_path):
    with pytest.raises(tl.TerralearnError, match="reading sensor log .*nowhere"):
        tl.read_log(tmp_path / "nowhere")
    with pytest.raises(tl.TerralearnError, match="loading scenario"):
        tl.simulate("atlantis", seed=1)


def test_learner_steps_through_the_log(mars_log):
    learner = tl.Learner(mars_log, seed=1)
    total = learner.events_left
    first = learner.step(100)
    assert learner.events_left == total - 100
    rest = learner.run()
    assert learner.events_left == 0
    reports = first + rest
    assert len(reports) == mars_log.n_stereo_frames
    assert all(r["outcome"] in {"mapped", "no_pose", "no_valid_range"} for r in reports)
    report = learner.report()
    assert report["frames_offered"] == mars_log.n_stereo_frames
    assert report["frames_mapped"] > 0
    layers = learner.map_layers()
    assert layers["letters"] == "ABCDEU"
    for name in ("class_code", "conservative_dpw", "dpw", "p_unknown", "touched", "height_m"):
        assert layers[name].shape == layers["shape"], name
    assert layers["cell_size_m"] == pytest.approx(0.2)
    assert np.isfinite(layers["height_m"][layers["point_count"] > 0]).all()


def test_learner_fed_by_hand(mars_log):
    learner = tl.Learner(mars_log, seed=1)
    assert learner.map_layers() is None
    odo = mars_log.streams()["odometry"]
    t0, rgb, points = mars_log.stereo_frame(0)
    assert rgb.dtype == np.uint8 and points.dtype == np.float32 and rgb.shape == points.shape
    for k in np.flatnonzero(odo["t_s"] <= t0 + 0.05):
        learner.on_odometry(odo["t_s"][k], odo["position_m"][k], odo["yaw_rad"][k],
                            roll_rad=odo["roll_rad"][k], pitch_rad=odo["pitch_rad"][k])
    report = learner.on_stereo_frame(t0, rgb, points)
    assert report["outcome"] == "mapped" and report["patches"] > 0
    assert learner.map_layers()["point_count"].sum() > 0
    learner.on_proprio(t0 - 1.0, t0, "B", dpw_lower=0.3, dpw_upper=0.4)
    assert learner.report()["labels"] == 1
    with pytest.raises(ValueError, match="traction_class"):
        learner.on_proprio(0.0, 1.0, "F")
    with pytest.raises(TypeError, match="left_rgb: expected a 3-D uint8"):
        learner.on_stereo_frame(t0, rgb.astype(np.float32), points)
    with pytest.raises(ValueError, match="points_in_camera_m: shape"):
        learner.on_stereo_frame(t0, rgb, points[:-1].copy())
    with pytest.raises(IndexError, match="stereo frame 9999"):
        mars_log.stereo_frame(9999)

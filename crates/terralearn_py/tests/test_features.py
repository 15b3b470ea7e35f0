"""Feature extractors: the CLI's numbers, and argument checks."""

import numpy as np
import pytest

import terralearn as tl


def test_vibration_matches_cli_on_a_continuous_signal(tmp_path, cli, rng):
    signal = rng.normal(scale=0.1, size=44_100 * 3 + 500)
    np.save(tmp_path / "s.npy", signal)
    cli("features", "vibration", "--in", tmp_path / "s.npy", "--out", tmp_path / "f.npy")
    want = np.load(tmp_path / "f.npy")
    with pytest.warns(RuntimeWarning, match="trailing partial segment of 500"):
        got = tl.vibration_features(signal)
    assert got.shape == (3, 558)
    np.testing.assert_array_equal(got, want)


def test_vibration_segments_float32_and_other_rates_match_cli(tmp_path, cli, rng):
    segments = rng.normal(size=(4, 200)).astype(np.float32)
    np.save(tmp_path / "s.npy", segments)
    cli("features", "vibration", "--in", tmp_path / "s.npy", "--out", tmp_path / "f.npy",
        "--sample-rate-hz", 100, "--segment-s", 2, "--max-freq-hz", 50)
    want = np.load(tmp_path / "f.npy")
    got, freqs = tl.vibration_features(segments, rate_hz=100.0, segment_s=2.0,
                                       max_freq_hz=50.0, return_frequencies=True)
    np.testing.assert_array_equal(got, want)
    assert freqs.shape == (got.shape[1],) and freqs[-1] <= 50.0


def test_torque_matches_cli(tmp_path, cli, rng):
    t = np.arange(0, 10, 1 / 26.7)
    tau = 1.5 + 0.2 * np.sin(t * 3) + rng.normal(scale=0.05, size=t.size)
    np.save(tmp_path / "tau.npy", np.column_stack([t, tau]))
    states = np.array([[0.0, 2.0], [3.0, 5.5], [9.9, 9.95]])
    (tmp_path / "states.csv").write_text(
        "t_start_s,t_end_s\n" + "".join(f"{a},{b}\n" for a, b in states)
    )
    cli("features", "torque", "--in", tmp_path / "tau.npy", "--states",
        tmp_path / "states.csv", "--out", tmp_path / "f.npy")
    with pytest.warns(RuntimeWarning, match="state 2"):
        got = tl.torque_features(t, tau, states)
    np.testing.assert_array_equal(got, np.load(tmp_path / "f.npy"))


@pytest.mark.parametrize("name", ["color", "texture"])
def test_image_features_match_cli(tmp_path, cli, rng, name):
    rgb = rng.random((37, 53, 3), dtype=np.float32)
    np.save(tmp_path / "rgb.npy", rgb)
    cli("features", name, "--in", tmp_path / "rgb.npy", "--out", tmp_path / "f.npy")
    fn = tl.color_features if name == "color" else tl.texture_features
    np.testing.assert_array_equal(fn(rgb), np.load(tmp_path / "f.npy"))


def test_uint8_png_matches_cli(tmp_path, cli, rng):
    PIL = pytest.importorskip("PIL.Image")
    rgb = rng.integers(0, 256, size=(40, 60, 3), dtype=np.uint8)
    PIL.fromarray(rgb).save(tmp_path / "rgb.png")
    for name, fn in [("color", tl.color_features), ("texture", tl.texture_features)]:
        cli("features", name, "--in", tmp_path / "rgb.png", "--out", tmp_path / "f.npy")
        np.testing.assert_array_equal(fn(rgb), np.load(tmp_path / "f.npy"))
    gray = rgb[:, :, 1].copy()
    PIL.fromarray(gray).save(tmp_path / "g.png")
    cli("features", "texture", "--in", tmp_path / "g.png", "--out", tmp_path / "f.npy")
    np.testing.assert_array_equal(tl.texture_features(gray), np.load(tmp_path / "f.npy"))


@pytest.mark.parametrize("per_patch", [False, True])
def test_geometry_matches_cli(tmp_path, cli, rng, per_patch):
    pts = np.column_stack([rng.uniform(0, 1, 500), rng.uniform(-0.5, 0.5, 500),
                           rng.normal(scale=0.01, size=500)])
    np.save(tmp_path / "p.npy", pts)
    args = ["--per-patch"] if per_patch else []
    cli("features", "geometry", "--in", tmp_path / "p.npy", "--out", tmp_path / "f.npy", *args)
    np.testing.assert_array_equal(tl.geometry_features(pts, per_patch=per_patch),
                                  np.load(tmp_path / "f.npy"))


def test_feature_shapes_without_the_cli(rng):
    rgb = rng.integers(0, 256, size=(24, 32, 3), dtype=np.uint8)
    assert tl.color_features(rgb).shape == (24, 32, 4)
    assert tl.texture_features(rgb).dtype == np.float32
    assert tl.texture_features(rgb[:, :, 0].copy()).shape == (24, 32, 9)
    f = tl.color_features(rgb.astype(np.float64) / 255)
    np.testing.assert_allclose(f, tl.color_features(rgb), atol=1e-6)


def test_bad_arrays_are_refused_with_the_argument_named(rng):
    rgb = rng.integers(0, 256, size=(24, 32, 3), dtype=np.uint8)
    with pytest.raises(TypeError, match=r"rgb: expected .*got an array of dtype int64"):
        tl.color_features(rgb.astype(np.int64))
    with pytest.raises(ValueError, match="rgb: the array must be C-contiguous"):
        tl.color_features(rgb[:, ::2])
    with pytest.raises(ValueError, match=r"rgb: expected shape \(H, W, 3\)"):
        tl.color_features(np.zeros((4, 4, 4), np.uint8))
    with pytest.raises(ValueError, match="must be finite and in"):
        tl.color_features(np.full((4, 4, 3), 2.0))
    with pytest.raises(TypeError, match="signal"):
        tl.vibration_features([1.0, 2.0])
    with pytest.raises(ValueError, match=r"points: expected shape \(N, 3\)"):
        tl.geometry_features(np.zeros((5, 2)))
    with pytest.raises(ValueError, match="torque_nm: 3 samples but t_s has 4"):
        tl.torque_features(np.arange(4.0), np.arange(3.0), np.zeros((1, 2)))
    with pytest.raises(tl.TerralearnError, match="vibration feature configuration"):
        tl.vibration_features(np.zeros(1000), rate_hz=1000.0, max_freq_hz=900.0)

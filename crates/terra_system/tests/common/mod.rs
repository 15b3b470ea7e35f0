//! Fixtures for the learner tests: one tiny simulated Mars traverse with
//! the stereo cameras on (small images, ~1.8 m, no belly images), written
//! once per test binary to a temporary folder and read back through
//! `terra_log` — the sensor part only.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use terra_log::SensorLog;

/// Stereo image width of the fixture, px (small so tests take seconds).
pub const WIDTH_PX: u32 = 160;
/// Stereo image height of the fixture, px.
pub const HEIGHT_PX: u32 = 120;

/// The tiny traverse: its log folder and sensor log.
pub struct Fixture {
    /// Keeps the folder alive for the test binary.
    _dir: tempfile::TempDir,
    /// The log folder.
    pub path: PathBuf,
    /// The sensor part.
    pub log: SensorLog,
}

/// The shared fixture (simulated on first use).
pub fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let mut s = terra_sim::Scenario::builtin("mars").expect("built-in mars scenario");
        s.drive.distance_m = 1.8;
        s.cameras.enabled = true;
        // The error model: a frame whose range file is removed has no range
        // (a log with right images would match its pair again).
        s.cameras.range = terra_sim::RangeSource::Model;
        s.cameras.stereo_width_px = WIDTH_PX;
        s.cameras.stereo_height_px = HEIGHT_PX;
        s.cameras.belly_rate_hz = 0.0;
        let sim = terra_sim::simulate(&s, 11).expect("tiny mars simulation");
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("mars-tiny");
        sim.write(&path).expect("write the tiny log");
        drop(sim);
        let log = terra_log::read_sensor_log(&path).expect("read the tiny log");
        Fixture {
            _dir: dir,
            path,
            log,
        }
    })
}

/// Copy the log folder (without its truth part) to `to`, so a test can
/// damage files.
pub fn copy_log(from: &Path, to: &Path) {
    fn copy_dir(from: &Path, to: &Path) {
        std::fs::create_dir_all(to).expect("create dir");
        for e in std::fs::read_dir(from).expect("read dir").flatten() {
            let p = e.path();
            let name = e.file_name();
            if name == terra_log::TRUTH_DIR {
                continue;
            }
            if p.is_dir() {
                copy_dir(&p, &to.join(&name));
            } else {
                std::fs::copy(&p, to.join(&name)).expect("copy file");
            }
        }
    }
    copy_dir(from, to);
}

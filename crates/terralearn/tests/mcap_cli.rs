//! The ROS 2 round trip through the real binary (issue 17): simulate a
//! short traverse with cameras, export it to MCAP, import the bag, and run
//! the learner on both logs: the maps must be the same bytes. The run's own
//! bag (`--mcap-out`) is decoded by the official Python reader when it is
//! installed.
#![allow(clippy::unwrap_used)]

use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_terralearn");

fn terralearn(args: &[&str]) -> String {
    let out = Command::new(BIN).args(args).output().unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "terralearn {args:?} failed:\n{text}");
    text
}

/// `terralearn simulate` of 1 m of the built-in `mars` scenario with
/// cameras, with `extra` options, into `out`.
fn simulate_mars(extra: &[&str], out: &str) -> String {
    let mut args = vec![
        "simulate",
        "--scenario",
        "mars",
        "--distance-m",
        "1",
        "--cameras",
        "--quiet",
    ];
    args.extend_from_slice(extra);
    args.extend(["--out", out]);
    terralearn(&args)
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn simulate_export_import_run_gives_the_same_map() {
    let dir = tempfile::tempdir().unwrap();
    let p = |s: &str| dir.path().join(s).to_string_lossy().into_owned();
    simulate_mars(&[], &p("a"));
    let export = terralearn(&[
        "log",
        "export",
        &p("a"),
        "--out",
        &p("a.mcap"),
        "--compression",
        "lz4",
    ]);
    assert!(export.contains("messages"), "{export}");
    let info = terralearn(&["log", "info", &p("a.mcap")]);
    assert!(
        info.contains("/stereo/points") && info.contains("sensor_msgs/msg/PointCloud2"),
        "{info}"
    );
    let import = terralearn(&["import", "mcap", &p("a.mcap"), "--out", &p("b")]);
    assert!(import.contains("stereo frames: "), "{import}");
    // The imported log is the sensor part of the original, file for file.
    for f in files(&dir.path().join("b")) {
        let (a, b) = (dir.path().join("a").join(&f), dir.path().join("b").join(&f));
        if a.is_file() {
            assert_eq!(
                std::fs::read(&a).unwrap(),
                std::fs::read(&b).unwrap(),
                "{f} differs"
            );
        }
    }
    terralearn(&[
        "run",
        "--log",
        &p("a"),
        "--every",
        "0",
        "--quiet",
        "--out",
        &p("ra"),
    ]);
    terralearn(&[
        "run",
        "--log",
        &p("b"),
        "--every",
        "0",
        "--quiet",
        "--out",
        &p("rb"),
        "--mcap-out",
        &p("rb.mcap"),
    ]);
    let (ma, mb) = (
        dir.path().join("ra/final/map"),
        dir.path().join("rb/final/map"),
    );
    let names = files(&ma);
    assert!(names.contains(&"map.json".to_owned()), "{names:?}");
    assert_eq!(names, files(&mb));
    for f in &names {
        assert_eq!(
            std::fs::read(ma.join(f)).unwrap(),
            std::fs::read(mb.join(f)).unwrap(),
            "map file {f} differs"
        );
    }
    // simulate --format mcap writes the same bag as simulate + log export.
    simulate_mars(
        &["--format", "mcap", "--compression", "lz4"],
        &p("direct.mcap"),
    );
    assert_eq!(
        std::fs::read(p("direct.mcap")).unwrap(),
        std::fs::read(p("a.mcap")).unwrap()
    );
    assert!(!Path::new(&p("direct.mcap.partial-log")).exists());

    let python = Command::new("python3")
        .args(["-c", "import mcap, mcap_ros2, numpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !python {
        eprintln!(
            "SKIP: python3 with mcap and mcap-ros2-support is not installed; --mcap-out was not decoded"
        );
        return;
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tools/mcap_check.py");
    let out = Command::new("python3")
        .arg(&script)
        .arg("verify-run")
        .arg(p("rb.mcap"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("foxglove_msgs/msg/Grid") && text.contains("poses in frame odom"),
        "{text}"
    );
    // Every proprioceptive label of the run is in the bag.
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("rb/summary.json")).unwrap())
            .unwrap();
    let labels: u64 = summary["outcome"]["labels_by_class"]
        .as_object()
        .unwrap()
        .values()
        .map(|v| v.as_u64().unwrap())
        .sum();
    assert!(
        text.contains(&format!("labels: {labels} in time order")),
        "{labels} labels in summary.json\n{text}"
    );
}

//! The real `terralearn` binary on corrupted input files (issue 16): every
//! subcommand that reads a user's file exits with a normal error code (1,
//! or 2 for a usage error), never a signal, an abort (134) or a panic
//! (101), and its message names the file.
//!
//! The CI slice runs a few mutants per command;
//! `cargo test -p terralearn --test fuzz_cli -- --ignored` runs about 800.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{BIN, TestResult};
use ndarray::{Array1, Array2, Array3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use terra_fuzz::mutate::{Kind, mutate};
use terra_fuzz::targets::Fixtures;

/// Which stream of the output must name the file (import prints the
/// reason a run was skipped in its report on stdout).
#[derive(Clone, Copy, PartialEq)]
enum Where {
    Stderr,
    Either,
}

/// One command to attack: the file whose mutants it reads, and its args.
struct Case {
    name: String,
    file: PathBuf,
    kind: Kind,
    seed: Vec<u8>,
    args: Vec<String>,
    named: Where,
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

fn args(list: &[&str]) -> Vec<String> {
    list.iter().map(|a| (*a).to_owned()).collect()
}

/// The cases, over the harness's fixtures plus a few CLI-only inputs in `dir`.
fn cases(fx: &Fixtures, dir: &Path) -> Result<Vec<Case>, Box<dyn std::error::Error>> {
    let root = fx.dir.path();
    let file_of = |name: &str| -> Result<(PathBuf, Kind, Vec<u8>), String> {
        let t = fx
            .targets
            .iter()
            .find(|t| t.name == name)
            .ok_or(format!("no target {name}"))?;
        Ok((t.file.clone(), t.kind, t.seeds[0].clone()))
    };
    // CLI-only inputs: features, a signal, a torque series, an image pair.
    let features = dir.join("features.npy");
    let x = Array2::from_shape_fn((4, 3), |(i, j)| (i as f64 - 1.5) * 0.3 + j as f64 * 0.1);
    terra_log::io::write_array2(&features, &x)?;
    let signal = dir.join("signal.npy");
    let sig = Array1::from_shape_fn(2000, |k| (k as f64 * 0.3).sin());
    terra_log::io::write_array_nd(&signal, &sig)?;
    let torque = dir.join("torque.npy");
    let tq = Array2::from_shape_fn((50, 2), |(i, j)| if j == 0 { i as f64 * 0.1 } else { 1.0 });
    terra_log::io::write_array2(&torque, &tq)?;
    let states = dir.join("states.csv");
    std::fs::write(&states, "t_start_s,t_end_s\n0.5,2.5\n")?;
    let (w, h) = (48, 32);
    let left = dir.join("left.png");
    let right = dir.join("right.png");
    for (p, shift) in [(&left, 0), (&right, 3)] {
        let rgb = Array3::from_shape_fn((h, w, 3), |(r, c, _)| {
            (((c + shift) * 37 + r * 11) % 251) as u8
        });
        std::fs::write(p, terra_log::camera::encode_png_rgb(p, &rgb)?)?;
    }
    let truth = dir.join("truth.npy");
    terra_log::io::write_array_nd(&truth, &Array2::<f32>::from_elem((h, w), 3.0))?;
    let out = |n: &str| s(&dir.join(n));
    let log = root.join("camera_log");
    let (model, _, model_seed) = file_of("svm model")?;
    let (data, _, data_seed) = file_of("svm libsvm data")?;
    let (mapping, _, mapping_seed) = file_of("import mapping toml")?;
    let (imu, _, imu_seed) = file_of("import csv imu_00.csv")?;
    let import_data = root.join("import_data");
    let mut c = Vec::new();
    let mut add = |name: &str, file: &Path, kind: Kind, seed: Vec<u8>, a: Vec<String>, named| {
        c.push(Case {
            name: name.to_owned(),
            file: file.to_owned(),
            kind,
            seed,
            args: a,
            named,
        });
    };
    for t in fx.targets.iter().filter(|t| {
        t.name.starts_with("log ")
            && !t.name.starts_with("log v2")
            && !t.name.contains("png")
            && !t.name.contains("range")
    }) {
        add(
            &format!("log info / {}", t.name),
            &t.file,
            t.kind,
            t.seeds[0].clone(),
            args(&["log", "info", &s(&log)]),
            Where::Stderr,
        );
    }
    let npy_seed = std::fs::read(&features)?;
    let predict_npy = args(&[
        "svm",
        "predict",
        "--npy",
        &s(&features),
        &s(&model),
        &out("p.txt"),
    ]);
    add(
        "svm predict --npy",
        &features,
        Kind::Npy,
        npy_seed,
        predict_npy,
        Where::Stderr,
    );
    let predict = args(&["svm", "predict", &s(&data), &s(&model), &out("p.txt")]);
    add(
        "svm predict (model)",
        &model,
        Kind::Text,
        model_seed,
        predict.clone(),
        Where::Stderr,
    );
    add(
        "svm predict (data)",
        &data,
        Kind::Text,
        data_seed,
        predict,
        Where::Stderr,
    );
    let vib = |input: &Path| {
        args(&[
            "features",
            "vibration",
            "--in",
            &s(input),
            "--out",
            &out("v.npy"),
            "--sample-rate-hz",
            "1000",
            "--max-freq-hz",
            "400",
        ])
    };
    add(
        "features vibration --in .npy",
        &signal,
        Kind::Npy,
        std::fs::read(&signal)?,
        vib(&signal),
        Where::Stderr,
    );
    let wav = log.join("vibration.wav");
    add(
        "features vibration --in .wav",
        &wav,
        Kind::Wav,
        std::fs::read(&wav)?,
        vib(&wav),
        Where::Stderr,
    );
    let tq_args = args(&[
        "features",
        "torque",
        "--in",
        &s(&torque),
        "--states",
        &s(&states),
        "--out",
        &out("t.npy"),
    ]);
    add(
        "features torque",
        &torque,
        Kind::Npy,
        std::fs::read(&torque)?,
        tq_args,
        Where::Stderr,
    );
    let color = args(&[
        "features",
        "color",
        "--in",
        &s(&left),
        "--out",
        &out("c.npy"),
    ]);
    add(
        "features color (png)",
        &left,
        Kind::Png,
        std::fs::read(&left)?,
        color,
        Where::Stderr,
    );
    let stereo = args(&[
        "stereo",
        "--left",
        &s(&left),
        "--right",
        &s(&right),
        "--out",
        &out("d.npy"),
        "--max-disparity",
        "16",
        "--truth",
        &s(&truth),
    ]);
    add(
        "stereo (right png)",
        &right,
        Kind::Png,
        std::fs::read(&right)?,
        stereo.clone(),
        Where::Stderr,
    );
    add(
        "stereo --truth",
        &truth,
        Kind::Npy,
        std::fs::read(&truth)?,
        stereo,
        Where::Stderr,
    );
    let import = args(&[
        "import",
        "csv",
        "--mapping",
        &s(&mapping),
        "--out",
        &out("imported"),
        "--dry-run",
        &s(&import_data),
    ]);
    add(
        "import csv (mapping)",
        &mapping,
        Kind::Toml,
        mapping_seed,
        import.clone(),
        Where::Either,
    );
    add(
        "import csv (data)",
        &imu,
        Kind::Text,
        imu_seed,
        import,
        Where::Either,
    );
    Ok(c)
}

/// Run `per_case` mutants of every case; returns the failures.
fn attack(per_case: usize) -> Result<(usize, Vec<String>), Box<dyn std::error::Error>> {
    let fx = Fixtures::new().map_err(|e| e.to_string())?;
    let dir = tempfile::tempdir()?;
    let cases = cases(&fx, dir.path())?;
    let mut failures = Vec::new();
    let mut runs = 0;
    for case in &cases {
        // The valid input must succeed, so the mutants test the parser, not the arguments.
        let ok = Command::new(BIN).args(&case.args).output()?;
        assert!(
            ok.status.success(),
            "{}: valid input failed: {}",
            case.name,
            String::from_utf8_lossy(&ok.stderr)
        );
        for i in 0..per_case {
            let mut rng = ChaCha8Rng::seed_from_u64(16_000 + i as u64);
            let m = mutate(case.kind, &case.seed, &mut rng);
            std::fs::write(&case.file, &m.bytes)?;
            let o = Command::new(BIN).args(&case.args).output()?;
            runs += 1;
            let stderr = String::from_utf8_lossy(&o.stderr);
            let text = match case.named {
                Where::Stderr => stderr.to_string(),
                Where::Either => format!("{stderr}{}", String::from_utf8_lossy(&o.stdout)),
            };
            let problem = match o.status.code() {
                Some(0) => None,
                Some(1 | 2) if text.contains(&s(&case.file)) => None,
                Some(1 | 2) => Some("error does not name the file".to_owned()),
                Some(code) => Some(format!("exit code {code}")),
                None => Some(format!("killed by a signal ({})", o.status)),
            };
            if let Some(p) = problem {
                failures.push(format!(
                    "{} mutant {i} ({}): {p}\n{stderr}",
                    case.name, m.how
                ));
            }
        }
        std::fs::write(&case.file, &case.seed)?;
    }
    Ok((runs, failures))
}

#[test]
fn cli_gives_clean_errors_on_corrupted_files() -> TestResult {
    let (runs, failures) = attack(6)?;
    assert!(runs >= 100, "{runs} runs");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    Ok(())
}

#[test]
#[ignore = "about 800 runs of the binary; run with --ignored"]
fn cli_gives_clean_errors_on_many_corrupted_files() -> TestResult {
    let (runs, failures) = attack(36)?;
    eprintln!(
        "{runs} runs of terralearn on corrupted files, {} failures",
        failures.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    Ok(())
}

/// The original abort: a 200-byte `.npy` whose header claims
/// 10^11 x 17 rows.
fn huge_npy(path: &Path) -> std::io::Result<()> {
    let dict = "{'descr': '<f8', 'fortran_order': False, 'shape': (100000000000, 17), }";
    let mut bytes = terra_fuzz::mutate::npy_with_header(dict, &[0u8; 72]);
    bytes.truncate(200);
    std::fs::write(path, bytes)
}

#[test]
fn every_npy_reading_subcommand_refuses_a_header_claiming_1e11_rows() -> TestResult {
    let fx = Fixtures::new().map_err(|e| e.to_string())?;
    let dir = tempfile::tempdir()?;
    let cases = cases(&fx, dir.path())?;
    let huge = dir.path().join("huge.npy");
    huge_npy(&huge)?;
    assert_eq!(std::fs::metadata(&huge)?.len(), 200);
    let h = s(&huge);
    let model = s(&fx.dir.path().join("svm.model"));
    let features = s(&dir.path().join("features.npy"));
    let labels = dir.path().join("labels.npy");
    terra_log::io::write_array_nd(&labels, &Array1::from_vec(vec![1.0f64, -1.0, 1.0, -1.0]))?;
    let labels = s(&labels);
    let o = |n: &str| s(&dir.path().join(n));
    let stereo = cases
        .iter()
        .find(|c| c.name == "stereo --truth")
        .map(|c| c.args.clone())
        .ok_or("no stereo case")?;
    let stereo: Vec<String> = stereo
        .iter()
        .map(|a| {
            if a.ends_with("truth.npy") {
                h.clone()
            } else {
                a.clone()
            }
        })
        .collect();
    // A log whose torque stream is the huge file.
    let log = fx.dir.path().join("camera_log");
    std::fs::copy(&huge, log.join("torque.npy"))?;
    let log_torque = s(&log.join("torque.npy"));
    let commands: Vec<(Vec<String>, String)> = vec![
        (
            args(&["svm", "train", "--npy", &h, &labels, &o("m")]),
            h.clone(),
        ),
        (
            args(&["svm", "train", "--npy", &features, &h, &o("m")]),
            h.clone(),
        ),
        (
            args(&["svm", "predict", "--npy", &h, &model, &o("p")]),
            h.clone(),
        ),
        (
            args(&[
                "svm",
                "predict",
                "--npy",
                &features,
                &model,
                &o("p"),
                "--labels",
                &h,
            ]),
            h.clone(),
        ),
        (
            args(&["features", "vibration", "--in", &h, "--out", &o("v.npy")]),
            h.clone(),
        ),
        (
            args(&[
                "features",
                "torque",
                "--in",
                &h,
                "--states",
                &o("s.csv"),
                "--out",
                &o("t.npy"),
            ]),
            h.clone(),
        ),
        (
            args(&["features", "color", "--in", &h, "--out", &o("c.npy")]),
            h.clone(),
        ),
        (
            args(&["features", "texture", "--in", &h, "--out", &o("x.npy")]),
            h.clone(),
        ),
        (
            args(&["features", "geometry", "--in", &h, "--out", &o("g.npy")]),
            h.clone(),
        ),
        (stereo, h.clone()),
        (args(&["log", "info", &s(&log)]), log_torque),
    ];
    std::fs::write(dir.path().join("s.csv"), "t_start_s,t_end_s\n0,1\n")?;
    for (a, file) in &commands {
        let out = Command::new(BIN).args(a).output()?;
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{a:?}: {stderr}");
        assert!(
            stderr.contains(file.as_str()),
            "{a:?} does not name {file}: {stderr}"
        );
        assert!(!stderr.contains("memory allocation"), "{a:?}: {stderr}");
    }
    Ok(())
}

/// A PNG whose header claims 20000 x 20000 pixels with a few bytes of data
/// is refused before decoding (the image crate's own limit would have let
/// it allocate up to 512 MiB), naming the file.
#[test]
fn png_claiming_more_pixels_than_its_data_is_refused() -> TestResult {
    let dir = tempfile::tempdir()?;
    let png = dir.path().join("big.png");
    let good = dir.path().join("good.png");
    let rgb = Array3::<u8>::from_elem((32, 48, 3), 9);
    let mut bytes = terra_log::camera::encode_png_rgb(&png, &rgb)?;
    std::fs::write(&good, &bytes)?;
    bytes[16..20].copy_from_slice(&20_000u32.to_be_bytes());
    bytes[20..24].copy_from_slice(&20_000u32.to_be_bytes());
    std::fs::write(&png, &bytes)?;
    let o = |n: &str| s(&dir.path().join(n));
    for a in [
        args(&["features", "color", "--in", &s(&png), "--out", &o("c.npy")]),
        args(&[
            "stereo",
            "--left",
            &s(&png),
            "--right",
            &s(&good),
            "--out",
            &o("d.npy"),
        ]),
    ] {
        let out = Command::new(BIN).args(&a).output()?;
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{a:?}: {stderr}");
        assert!(
            stderr.contains(&s(&png)) && stderr.contains("20000 x 20000"),
            "{stderr}"
        );
    }
    Ok(())
}

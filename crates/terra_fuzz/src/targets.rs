//! The parsers under attack, each with valid seed files written by the
//! project's own writers, in a scratch folder.

use std::io::BufReader;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use ndarray::{Array2, Array3};
use terra_core::learn::Fit;
use terra_core::{TerrainPrediction, Timestamp};
use terra_learn::svm::{self, Kernel, SvmParams};
use terra_log::{
    BELLY_CAMERA, CameraInfo, STEREO_CAMERA, StereoFrame, read_belly_frame, read_manifest,
    read_sensor_log, read_stereo_frame, read_stereo_pair, write_belly_frame, write_sensor_log,
    write_stereo_frame, write_stereo_right,
};

use crate::mutate::Kind;

/// A parse of the files in a target's fixture: `Err` carries the error's
/// `Display` (with its sources, as the CLI prints it).
pub type ParseFn = Arc<dyn Fn() -> Result<(), String> + Send + Sync>;

/// One parser and the file it reads.
#[derive(Clone)]
pub struct Target {
    /// Name in reports, e.g. `"log npy torque.npy"`.
    pub name: String,
    /// Structure of the file, for the mutators.
    pub kind: Kind,
    /// The file the mutants are written to (inside a valid fixture).
    pub file: PathBuf,
    /// Valid contents of the file; mutant `i` starts from seed `i % len`.
    /// Seed 0 is what the fixture holds between mutants.
    pub seeds: Vec<Vec<u8>>,
    /// The parse, reading `file` (and the rest of its fixture).
    pub parse: ParseFn,
    /// Other files an error may name instead of `file`: the import
    /// mapping's parse also reads the CSV data, and a column the mutated
    /// mapping asks for and the CSV lacks is reported at the CSV, with
    /// the column's name.
    pub also_named: Vec<PathBuf>,
}

impl std::fmt::Debug for Target {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Target")
            .field("name", &self.name)
            .field("kind", &self.kind)
            .field("file", &self.file)
            .finish_non_exhaustive()
    }
}

/// The fixtures of every target, in a temporary folder removed on drop.
#[derive(Debug)]
pub struct Fixtures {
    /// The scratch folder (kept alive while the targets are used).
    pub dir: tempfile::TempDir,
    /// Every target.
    pub targets: Vec<Target>,
}

type BoxError = Box<dyn std::error::Error + Send + Sync>;

fn chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut source = e.source();
    while let Some(inner) = source {
        s.push_str(": ");
        s.push_str(&inner.to_string());
        source = inner.source();
    }
    s
}

fn err_string<E: std::error::Error>(e: E) -> String {
    chain(&e)
}

fn target(name: String, kind: Kind, file: PathBuf, parse: ParseFn) -> Result<Target, BoxError> {
    let seed = std::fs::read(&file)?;
    Ok(Target {
        name,
        kind,
        file,
        seeds: vec![seed],
        parse,
        also_named: Vec::new(),
    })
}

fn kind_of(path: &Path) -> Kind {
    match path.extension().and_then(|e| e.to_str()) {
        Some("npy") => Kind::Npy,
        Some("wav") => Kind::Wav,
        Some("png") => Kind::Png,
        Some("json") => Kind::Json,
        Some("toml") => Kind::Toml,
        Some("mcap") => Kind::Mcap,
        _ => Kind::Text,
    }
}

/// Files of `dir` (one level) and of its sub-folders `subs`, sorted.
fn files_in(dir: &Path, subs: &[&str]) -> Result<Vec<PathBuf>, BoxError> {
    let mut out = Vec::new();
    for d in std::iter::once(dir.to_owned()).chain(subs.iter().map(|s| dir.join(s))) {
        if !d.is_dir() {
            continue;
        }
        for e in std::fs::read_dir(&d)? {
            let p = e?.path();
            if p.is_file() {
                out.push(p);
            }
        }
    }
    out.sort();
    Ok(out)
}

fn camera_info(name: &str, folder: &str, w: u32, h: u32, baseline: Option<f64>) -> CameraInfo {
    let mut c = terra_log::sample::camera_info(name, folder, w, h);
    c.stereo_baseline_m = baseline;
    c
}

/// The sample rover log with a stereo rig (8x6 pairs with range) and a
/// belly camera (4x3), written to `dir`.
fn write_camera_log(dir: &Path) -> Result<(), BoxError> {
    let mut log = terra_log::sample::rover_log(2.0);
    log.manifest.cameras = vec![
        camera_info(STEREO_CAMERA, "stereo", 8, 6, Some(0.12)),
        camera_info(BELLY_CAMERA, "belly", 4, 3, None),
    ];
    log.stereo_frames = Some(vec![Timestamp::ZERO, Timestamp::from_secs_f64(1.0)]);
    log.belly_frames = Some(vec![Timestamp::from_secs_f64(0.5)]);
    write_sensor_log(dir, &log)?;
    for k in 0..2 {
        let frame = StereoFrame {
            left_rgb: Array3::from_shape_fn((6, 8, 3), |(r, c, ch)| {
                (r * 40 + c * 5 + ch + k) as u8
            }),
            points_in_camera_m: Array3::from_shape_fn((6, 8, 3), |(r, c, ch)| {
                if r == 0 {
                    f32::NAN
                } else {
                    (r * 8 + c) as f32 * 0.1 + ch as f32
                }
            }),
        };
        write_stereo_frame(dir, &log.manifest, k, &frame)?;
        let right = Array3::from_shape_fn((6, 8, 3), |(r, c, ch)| (r * 30 + c * 7 + ch) as u8);
        write_stereo_right(dir, &log.manifest, k, &right)?;
    }
    write_belly_frame(dir, &log.manifest, 0, &Array3::from_elem((3, 4, 3), 77u8))?;
    Ok(())
}

/// Read a log whole, and every camera frame it lists.
fn read_log_and_frames(dir: &Path) -> Result<(), String> {
    let log = read_sensor_log(dir).map_err(err_string)?;
    let n_stereo = log.stereo_frames.as_ref().map_or(0, Vec::len);
    for k in 0..n_stereo {
        read_stereo_frame(dir, &log.manifest, k).map_err(err_string)?;
        read_stereo_pair(dir, &log.manifest, k).map_err(err_string)?;
    }
    for k in 0..log.belly_frames.as_ref().map_or(0, Vec::len) {
        read_belly_frame(dir, &log.manifest, k).map_err(err_string)?;
    }
    Ok(())
}

/// Targets over every file of a log folder: the manifest, each `.npy`
/// stream, the WAV, CSVs, and camera frames (parsed by reading the frame).
fn log_targets(name: &str, dir: &Path) -> Result<Vec<Target>, BoxError> {
    let mut out = Vec::new();
    for file in files_in(dir, &["stereo", "belly"])? {
        let rel = file.strip_prefix(dir)?.to_string_lossy().replace('\\', "/");
        let kind = kind_of(&file);
        let what = match kind {
            Kind::Npy if rel.ends_with("_range.npy") => "range npy",
            Kind::Npy => "npy",
            Kind::Wav => "wav",
            Kind::Png => "png",
            Kind::Json => "manifest",
            _ => "csv",
        };
        let d = dir.to_owned();
        let parse: ParseFn = if kind == Kind::Png || rel.ends_with("_range.npy") {
            // A frame is read on its own (the log reader lists frames by time).
            let k: usize = rel
                .rsplit('/')
                .next()
                .and_then(|f| f.get(..6))
                .and_then(|n| n.parse().ok())
                .unwrap_or(0);
            let belly = rel.starts_with("belly/");
            let right = rel.ends_with("_right.png");
            Arc::new(move || {
                let m = read_manifest(&d).map_err(err_string)?;
                if belly {
                    read_belly_frame(&d, &m, k).map(drop).map_err(err_string)
                } else if right {
                    read_stereo_pair(&d, &m, k).map(drop).map_err(err_string)
                } else {
                    read_stereo_frame(&d, &m, k).map_err(err_string)?;
                    read_stereo_pair(&d, &m, k).map(drop).map_err(err_string)
                }
            })
        } else {
            Arc::new(move || read_log_and_frames(&d))
        };
        out.push(target(format!("{name} {what} {rel}"), kind, file, parse)?);
    }
    Ok(out)
}

fn scenario_targets(dir: &Path) -> Result<Vec<Target>, BoxError> {
    let file = dir.join("scenario.toml");
    let seeds: Vec<Vec<u8>> = terra_sim::scenario::BUILTINS
        .iter()
        .map(|(_, text)| text.as_bytes().to_vec())
        .collect();
    std::fs::write(&file, &seeds[0])?;
    let f = file.clone();
    let parse: ParseFn = Arc::new(move || {
        let path = f.to_string_lossy().into_owned();
        terra_sim::Scenario::load(&path)
            .map(drop)
            .map_err(err_string)
    });
    let mut t = target("scenario toml".to_owned(), Kind::Toml, file, parse)?;
    t.seeds = seeds;
    Ok(vec![t])
}

/// Wrap a reader-API parse so its error names the file, as the CLI does
/// (`with_context`); the CLI harness checks the real wrapping.
fn with_file<T, E: std::error::Error>(path: &Path, r: Result<T, E>) -> Result<T, String> {
    r.map_err(|e| format!("{}: {}", path.display(), chain(&e)))
}

fn svm_targets(dir: &Path) -> Result<Vec<Target>, BoxError> {
    // Two interleaved classes in 3-D, some features zero (sparse rows).
    let x = Array2::from_shape_fn((24, 3), |(i, j)| {
        if (i + j) % 4 == 0 {
            0.0
        } else {
            ((i * 7 + j * 3) % 11) as f64 / 11.0 - 0.5 + if i % 2 == 0 { 0.4 } else { -0.4 }
        }
    });
    let y: Vec<i32> = (0..24).map(|i| if i % 2 == 0 { 1 } else { -1 }).collect();
    let data_file = dir.join("train.libsvm");
    let mut bytes = Vec::new();
    let labels: Vec<f64> = y.iter().map(|&v| f64::from(v)).collect();
    svm::write_data(&mut bytes, x.view(), &labels)?;
    std::fs::write(&data_file, &bytes)?;
    let dataset = terra_learn::Dataset::new(x, y)?;
    let mut model_seeds = Vec::new();
    for params in [
        SvmParams::c_svc(Kernel::Rbf { gamma: 0.5 }).probability(true),
        SvmParams::one_class(Kernel::Linear),
        SvmParams::c_svc(Kernel::Polynomial {
            degree: 2,
            gamma: 1.0,
            coef0: 0.5,
        }),
    ] {
        let model = params.fit(&dataset)?;
        let mut b = Vec::new();
        svm::write_model(&mut b, &model)?;
        model_seeds.push(b);
    }
    let model_file = dir.join("svm.model");
    std::fs::write(&model_file, &model_seeds[0])?;
    let f = data_file.clone();
    let data_parse: ParseFn = Arc::new(move || {
        let file = std::fs::File::open(&f).map_err(|e| format!("{}: {e}", f.display()))?;
        let sparse = with_file(&f, svm::read_data(BufReader::new(file)))?;
        with_file(&f, sparse.to_dataset(None)).map(drop)
    });
    let f = model_file.clone();
    let model_parse: ParseFn = Arc::new(move || {
        let file = std::fs::File::open(&f).map_err(|e| format!("{}: {e}", f.display()))?;
        let model = with_file(&f, svm::read_model(BufReader::new(file)))?;
        // A model that reads must also predict without panicking.
        let x = Array2::<f64>::from_elem((2, model.n_features().min(1 << 16)), 0.25);
        with_file(&f, model.predict_labels(x.view())).map(drop)
    });
    let mut model_target = target("svm model".to_owned(), Kind::Text, model_file, model_parse)?;
    model_target.seeds = model_seeds;
    Ok(vec![
        target(
            "svm libsvm data".to_owned(),
            Kind::Text,
            data_file,
            data_parse,
        )?,
        model_target,
    ])
}

fn import_targets(dir: &Path) -> Result<Vec<Target>, BoxError> {
    let data = dir.join("import_data");
    let run_dir = data.join("SNOW");
    std::fs::create_dir_all(&run_dir)?;
    let imu_file = run_dir.join("imu_00.csv");
    let pro_file = run_dir.join("pro_00.csv");
    std::fs::write(&imu_file, terra_import::sample::imu_csv(200, 0.01))?;
    std::fs::write(&pro_file, terra_import::sample::pro_csv(20))?;
    let mapping_file = dir.join("mapping.toml");
    std::fs::write(&mapping_file, terra_import::sample::MAPPING)?;
    let borealtc = include_str!("../../../examples/mappings/borealtc.toml");
    let import = move |mapping_file: &Path, data: &Path| -> Result<(), String> {
        let mapping = terra_import::Mapping::from_file(mapping_file).map_err(err_string)?;
        let outcome =
            terra_import::import_runs(&mapping, &[data.to_owned()]).map_err(err_string)?;
        match outcome.skipped.first() {
            Some(s) => Err(chain(&s.reason)),
            None => Ok(()),
        }
    };
    let (m, d) = (mapping_file.clone(), data.clone());
    let mapping_parse: ParseFn = Arc::new(move || {
        // A mapping that reads is also used on the data.
        import(&m, &d)
    });
    let mut mapping_target = target(
        "import mapping toml".to_owned(),
        Kind::Toml,
        mapping_file.clone(),
        mapping_parse,
    )?;
    mapping_target.also_named = vec![imu_file.clone(), pro_file.clone()];
    // The shipped BorealTC mapping, parsed alone (its data is not here).
    let borealtc_file = dir.join("borealtc.toml");
    std::fs::write(&borealtc_file, borealtc)?;
    let f = borealtc_file.clone();
    let borealtc_parse: ParseFn = Arc::new(move || {
        terra_import::Mapping::from_file(&f)
            .map(drop)
            .map_err(err_string)
    });
    let borealtc_target = target(
        "import mapping toml borealtc.toml".to_owned(),
        Kind::Toml,
        borealtc_file,
        borealtc_parse,
    )?;
    let mut out = vec![mapping_target, borealtc_target];
    for file in [imu_file, pro_file] {
        let (m, d) = (mapping_file.clone(), data.clone());
        let name = format!(
            "import csv {}",
            file.file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
        );
        out.push(target(
            name,
            Kind::Text,
            file,
            Arc::new(move || import(&m, &d)),
        )?);
    }
    Ok(out)
}

fn map_targets(dir: &Path) -> Result<Vec<Target>, BoxError> {
    use terra_core::grid::PatchIndex;
    use terra_map::{ClassLegend, FrameObservation, PatchTopography, TerrainMap};
    let mut map = TerrainMap::new(ClassLegend::traction(0.8)?);
    let mut obs = Vec::new();
    for f in 2..7 {
        for r in -2..2 {
            let p = PatchIndex {
                forward: f,
                right: r,
            };
            let h = 0.01 * f64::from(f + r);
            obs.push(FrameObservation {
                patch: p,
                topography: Some(PatchTopography::from_heights(p, &[h - 0.005, h + 0.005])?),
                geometry: Some([0.05, 1e-4, 1e-4, 0.01]),
                probabilities: Some(TerrainPrediction::new(vec![
                    0.1, 0.6, 0.1, 0.1, 0.05, 0.05,
                ])?),
            });
        }
    }
    map.update_from_frame(Timestamp::from_secs_f64(10.0), &obs);
    let map_dir = dir.join("map");
    terra_run::map_file::write_map_data(
        &map_dir,
        &map,
        &terra_run::map_file::MapSnapshotInfo::default(),
    )?;
    let mut out = Vec::new();
    for file in files_in(&map_dir, &[])? {
        let rel = file
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let d = map_dir.clone();
        let parse: ParseFn = Arc::new(move || {
            terra_run::map_file::read_map_data(&d)
                .map(drop)
                .map_err(err_string)
        });
        out.push(target(format!("map {rel}"), kind_of(&file), file, parse)?);
    }
    Ok(out)
}

/// MCAP bags written by `terra_ros::export_log` from the camera log,
/// uncompressed and zstd-chunked; a parse summarizes the bag and imports
/// it with the built-in mapping into a fresh folder.
fn mcap_targets(dir: &Path, log_dir: &Path) -> Result<Vec<Target>, BoxError> {
    let scratch = dir.join("mcap_out");
    std::fs::create_dir_all(&scratch)?;
    let mut out = Vec::new();
    for (name, compression) in [
        ("uncompressed", terra_ros::Compression::None),
        ("zstd", terra_ros::Compression::Zstd),
    ] {
        let file = dir.join(format!("log_{name}.mcap"));
        terra_ros::export_log(log_dir, &file, compression)?;
        let (f, s) = (file.clone(), scratch.clone());
        let parse: ParseFn = Arc::new(move || {
            terra_ros::summarize(&f).map_err(err_string)?;
            let into = tempfile::tempdir_in(&s).map_err(|e| e.to_string())?;
            terra_ros::import_bag(
                &f,
                &terra_ros::McapMapping::terralearn(),
                &into.path().join("log"),
            )
            .map(drop)
            .map_err(err_string)
        });
        out.push(target(format!("mcap {name}"), Kind::Mcap, file, parse)?);
    }
    Ok(out)
}

impl Fixtures {
    /// Write every fixture into a new temporary folder and list the
    /// targets; checks that each target's parse accepts its valid file.
    ///
    /// # Errors
    /// When a writer fails, or a parser rejects a valid seed file.
    pub fn new() -> Result<Fixtures, BoxError> {
        let dir = tempfile::tempdir()?;
        let root = dir.path();
        let camera_log = root.join("camera_log");
        write_camera_log(&camera_log)?;
        let channel_log = root.join("channel_log");
        write_sensor_log(&channel_log, &terra_log::sample::channel_log(2.0))?;
        let mut targets = log_targets("log", &camera_log)?;
        targets.extend(log_targets("log v2", &channel_log)?);
        targets.extend(scenario_targets(root)?);
        targets.extend(svm_targets(root)?);
        targets.extend(import_targets(root)?);
        targets.extend(map_targets(root)?);
        targets.extend(mcap_targets(root, &camera_log)?);
        for t in &targets {
            for (i, seed) in t.seeds.iter().enumerate() {
                std::fs::write(&t.file, seed)?;
                (t.parse)().map_err(|e| format!("{}: valid seed {i} rejected: {e}", t.name))?;
            }
            std::fs::write(&t.file, &t.seeds[0])?;
        }
        Ok(Fixtures { dir, targets })
    }
}

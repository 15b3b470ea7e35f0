//! `terralearn svm train|predict`: LIBSVM's `svm-train` / `svm-predict` on
//! plain files, with LIBSVM's flag names, backed by `terra_learn::svm`.
//!
//! LIBSVM's flags (`-w1 0.05`, `-w-1 2`, `-h 0`) do not fit clap's model, so
//! the arguments after the subcommand are parsed here by hand.

use std::fs::File;
use std::io::{BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use ndarray::{Array1, Array2};
use terra_core::learn::Fit;
use terra_learn::Dataset;
use terra_learn::svm::{self, Kernel, SvmKind, SvmModel, SvmParams};

/// Subcommands of `terralearn svm`.
#[derive(Debug, clap::Subcommand)]
pub enum SvmCommand {
    /// Train a model (LIBSVM svm-train flags; `terralearn svm train --help`).
    #[command(disable_help_flag = true)]
    Train {
        /// svm-train arguments: [options] TRAIN_FILE [MODEL_FILE].
        #[arg(trailing_var_arg = true, allow_hyphen_values = true, num_args = 0..)]
        args: Vec<String>,
    },
    /// Predict with a model (LIBSVM svm-predict flags; `terralearn svm predict --help`).
    #[command(disable_help_flag = true)]
    Predict {
        /// svm-predict arguments: [options] TEST_FILE MODEL_FILE OUTPUT_FILE.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true, num_args = 0..)]
        args: Vec<String>,
    },
}

const TRAIN_USAGE: &str = "\
Usage: terralearn svm train [options] TRAIN_FILE [MODEL_FILE]
       terralearn svm train --npy [options] FEATURES.npy LABELS.npy [MODEL_FILE]
options (as LIBSVM svm-train):
-s svm_type : 0 -- C-SVC (multi-class, one-vs-one) (default), 2 -- one-class SVM
-t kernel_type : 0 -- linear, 1 -- polynomial (gamma*u'*v + coef0)^degree,
                 2 -- radial basis function exp(-gamma*|u-v|^2) (default), 3 -- sigmoid tanh(gamma*u'*v + coef0)
-d degree : degree of the polynomial kernel (default 3)
-g gamma : gamma of the kernel (default 1/num_features)
-r coef0 : coef0 of the kernel (default 0)
-c cost : the parameter C of C-SVC (default 1)
-n nu : the parameter nu of one-class SVM (default 0.5)
-m cachesize : kernel cache in MB (default 100)
-e epsilon : tolerance of the termination criterion (default 0.001)
-h shrinking : whether to use the shrinking heuristics, 0 or 1 (default 1)
-b probability_estimates : whether to train for probability estimates, 0 or 1 (default 0)
-wi weight : set the parameter C of class i to weight*C (default 1), e.g. -w1 0.05 or -w-1 2
-v n : n-fold cross validation mode (prints the accuracy, writes no model)
-q : quiet mode (no outputs)
--seed N : seed of the probability / cross-validation folds (default 42)
--npy : read dense features (N x D, float64 or float32) and labels (N, integer or float) from .npy files
";

const PREDICT_USAGE: &str = "\
Usage: terralearn svm predict [options] TEST_FILE MODEL_FILE OUTPUT_FILE
       terralearn svm predict --npy [--labels LABELS.npy] [options] FEATURES.npy MODEL_FILE OUTPUT_FILE
options (as LIBSVM svm-predict):
-b probability_estimates : whether to predict probability estimates, 0 or 1 (default 0)
-q : quiet mode (no outputs)
--decision-values : write each label followed by its decision values (one per class pair)
--npy : read dense features from a .npy file (N x D, float64 or float32)
--labels FILE : true labels (.npy) for the accuracy report in --npy mode
";

/// Run the subcommand.
///
/// # Errors
/// Bad flags, unreadable or malformed inputs, training or prediction errors.
pub fn run(command: SvmCommand) -> Result<()> {
    match command {
        SvmCommand::Train { args } => train(&args),
        SvmCommand::Predict { args } => predict(&args),
    }
}

fn value<'a>(args: &'a [String], i: &mut usize, flag: &str) -> Result<&'a str> {
    *i += 1;
    args.get(*i)
        .map(String::as_str)
        .with_context(|| format!("option {flag} needs a value"))
}

fn number<T: std::str::FromStr>(text: &str, flag: &str) -> Result<T> {
    text.parse()
        .ok()
        .with_context(|| format!("option {flag}: '{text}' is not a valid number"))
}

#[derive(Debug)]
struct TrainOptions {
    svm_type: i32,
    kernel_type: i32,
    degree: u32,
    gamma: Option<f64>,
    coef0: f64,
    c: f64,
    nu: f64,
    cache_mb: f64,
    eps: f64,
    shrinking: bool,
    probability: bool,
    weights: Vec<(i32, f64)>,
    folds: Option<usize>,
    quiet: bool,
    seed: u64,
    npy: bool,
    files: Vec<String>,
}

fn parse_train(args: &[String]) -> Result<Option<TrainOptions>> {
    let mut o = TrainOptions {
        svm_type: 0,
        kernel_type: 2,
        degree: 3,
        gamma: None,
        coef0: 0.0,
        c: 1.0,
        nu: 0.5,
        cache_mb: 100.0,
        eps: 1e-3,
        shrinking: true,
        probability: false,
        weights: Vec::new(),
        folds: None,
        quiet: false,
        seed: svm::DEFAULT_SEED,
        npy: false,
        files: Vec::new(),
    };
    let mut i = 0;
    while i < args.len() {
        let a = args[i].as_str();
        match a {
            "--help" => return Ok(None),
            "--npy" => o.npy = true,
            "--seed" => o.seed = number(value(args, &mut i, a)?, a)?,
            "-q" => o.quiet = true,
            "-s" => o.svm_type = number(value(args, &mut i, a)?, a)?,
            "-t" => o.kernel_type = number(value(args, &mut i, a)?, a)?,
            "-d" => o.degree = number(value(args, &mut i, a)?, a)?,
            "-g" => o.gamma = Some(number(value(args, &mut i, a)?, a)?),
            "-r" => o.coef0 = number(value(args, &mut i, a)?, a)?,
            "-c" => o.c = number(value(args, &mut i, a)?, a)?,
            "-n" => o.nu = number(value(args, &mut i, a)?, a)?,
            "-m" => o.cache_mb = number(value(args, &mut i, a)?, a)?,
            "-e" => o.eps = number(value(args, &mut i, a)?, a)?,
            "-h" => o.shrinking = number::<i32>(value(args, &mut i, a)?, a)? != 0,
            "-b" => o.probability = number::<i32>(value(args, &mut i, a)?, a)? != 0,
            "-v" => {
                let n: usize = number(value(args, &mut i, a)?, a)?;
                if n < 2 {
                    bail!("-v: n-fold cross validation needs n >= 2");
                }
                o.folds = Some(n);
            }
            "-p" => bail!(
                "-p (epsilon-SVR) is not supported: terralearn trains C-SVC (-s 0) and one-class (-s 2)"
            ),
            _ if a.starts_with("-w") && a.len() > 2 => {
                let label: i32 = number(&a[2..], "-wi")?;
                let w: f64 = number(value(args, &mut i, a)?, a)?;
                o.weights.retain(|(l, _)| *l != label);
                o.weights.push((label, w));
            }
            _ if a.starts_with('-') && a.len() > 1 && a.parse::<f64>().is_err() => {
                bail!("unknown option {a}\n{TRAIN_USAGE}")
            }
            _ => o.files.push(a.to_string()),
        }
        i += 1;
    }
    Ok(Some(o))
}

fn read_npy_features(path: &Path) -> Result<Array2<f64>> {
    let f64s: std::result::Result<Array2<f64>, _> = terra_log::io::read_npy_checked(path);
    match f64s {
        Ok(x) => Ok(x),
        Err(_) => {
            let x: Array2<f32> = terra_log::io::read_npy_checked(path).with_context(|| {
                format!(
                    "reading {}: expected a 2-D float64 or float32 .npy array (rows = samples)",
                    path.display()
                )
            })?;
            Ok(x.mapv(f64::from))
        }
    }
}

fn read_npy_labels(path: &Path) -> Result<Vec<i32>> {
    let context = || {
        format!(
            "reading {}: expected a 1-D integer or float .npy array of labels",
            path.display()
        )
    };
    if let Ok(y) = terra_log::io::read_npy_checked::<i64, ndarray::Ix1>(path) {
        return y
            .iter()
            .map(|&v| i32::try_from(v).with_context(|| format!("label {v} out of range")))
            .collect();
    }
    if let Ok(y) = terra_log::io::read_npy_checked::<i32, ndarray::Ix1>(path) {
        return Ok(y.to_vec());
    }
    let y: Array1<f64> = match terra_log::io::read_npy_checked(path) {
        Ok(y) => y,
        Err(_) => terra_log::io::read_npy_checked::<f32, ndarray::Ix1>(path)
            .with_context(context)?
            .mapv(f64::from),
    };
    y.iter()
        .map(|&v| {
            if v.fract() == 0.0 && v.abs() < 2e9 {
                Ok(v as i32)
            } else {
                bail!("{}: label {v} is not an integer", path.display())
            }
        })
        .collect()
}

fn read_libsvm_file(path: &Path) -> Result<svm::SparseData> {
    let file = File::open(path).with_context(|| format!("opening {}", path.display()))?;
    svm::read_data(BufReader::new(file))
        .with_context(|| format!("reading LIBSVM data file {}", path.display()))
}

fn train(args: &[String]) -> Result<()> {
    let Some(o) = parse_train(args)? else {
        print!("{TRAIN_USAGE}");
        return Ok(());
    };
    let (data, model_path) = if o.npy {
        let [features, labels, rest @ ..] = o.files.as_slice() else {
            bail!("--npy needs FEATURES.npy LABELS.npy [MODEL_FILE]\n{TRAIN_USAGE}");
        };
        let x = read_npy_features(Path::new(features))?;
        let y = read_npy_labels(Path::new(labels))?;
        let data = Dataset::new(x, y).with_context(|| format!("{features} / {labels}"))?;
        let model = match rest {
            [] => default_model_path(features),
            [m] => PathBuf::from(m),
            _ => bail!("too many file arguments\n{TRAIN_USAGE}"),
        };
        (data, model)
    } else {
        let (train_file, model) = match o.files.as_slice() {
            [t] => (t, default_model_path(t)),
            [t, m] => (t, PathBuf::from(m)),
            _ => bail!("expected TRAIN_FILE [MODEL_FILE]\n{TRAIN_USAGE}"),
        };
        let sparse = read_libsvm_file(Path::new(train_file))?;
        let data = sparse
            .to_dataset(None)
            .with_context(|| format!("reading {train_file}"))?;
        (data, model)
    };
    if data.n_features() == 0 {
        bail!("the training data has no features");
    }
    let gamma = o.gamma.unwrap_or(1.0 / data.n_features() as f64);
    let kernel = match o.kernel_type {
        0 => Kernel::Linear,
        1 => Kernel::Polynomial {
            degree: o.degree,
            gamma,
            coef0: o.coef0,
        },
        2 => Kernel::Rbf { gamma },
        3 => Kernel::Sigmoid {
            gamma,
            coef0: o.coef0,
        },
        4 => bail!("-t 4 (precomputed kernel) is not supported"),
        t => bail!("-t {t}: unknown kernel type (0 linear, 1 polynomial, 2 rbf, 3 sigmoid)"),
    };
    let mut params = match o.svm_type {
        0 => SvmParams::c_svc(kernel),
        2 => SvmParams::one_class(kernel),
        s => bail!(
            "-s {s} is not supported: terralearn trains C-SVC (-s 0) and one-class SVMs (-s 2)"
        ),
    }
    .c(o.c)
    .nu(o.nu)
    .cache_size_mb(o.cache_mb)
    .tolerance(o.eps)
    .shrinking(o.shrinking)
    .probability(o.probability)
    .seed(o.seed);
    for &(label, w) in &o.weights {
        params = params.class_weight(label, w);
    }
    if let Some(folds) = o.folds {
        let cv = svm::cross_validate(&params, &data, folds, o.seed).context("cross-validation")?;
        println!("Cross Validation Accuracy = {}%", 100.0 * cv.accuracy);
        return Ok(());
    }
    let model = params.fit(&data).context("training the SVM")?;
    let file =
        File::create(&model_path).with_context(|| format!("creating {}", model_path.display()))?;
    let mut w = BufWriter::new(file);
    svm::write_model(&mut w, &model)
        .with_context(|| format!("writing {}", model_path.display()))?;
    w.flush()
        .with_context(|| format!("writing {}", model_path.display()))?;
    if !o.quiet {
        let kind = match model.kind() {
            SvmKind::CSvc => "C-SVC",
            SvmKind::OneClass => "one-class SVM",
        };
        eprintln!(
            "trained a {kind} on {} samples x {} features: {} support vectors; model written to {}",
            data.n_samples(),
            data.n_features(),
            model.n_support_vectors(),
            model_path.display()
        );
    }
    Ok(())
}

fn default_model_path(train_file: &str) -> PathBuf {
    let name = Path::new(train_file)
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    PathBuf::from(format!("{name}.model"))
}

fn read_model_file(path: &Path) -> Result<SvmModel> {
    let file = File::open(path).with_context(|| format!("opening {}", path.display()))?;
    svm::read_model(BufReader::new(file))
        .with_context(|| format!("reading LIBSVM model file {}", path.display()))
}

fn predict(args: &[String]) -> Result<()> {
    let mut probability = false;
    let mut quiet = false;
    let mut npy = false;
    let mut with_decision = false;
    let mut labels_path = None;
    let mut files = Vec::new();
    let mut i = 0;
    while i < args.len() {
        let a = args[i].as_str();
        match a {
            "--help" => {
                print!("{PREDICT_USAGE}");
                return Ok(());
            }
            "-b" => probability = number::<i32>(value(args, &mut i, a)?, a)? != 0,
            "-q" => quiet = true,
            "--npy" => npy = true,
            "--decision-values" => with_decision = true,
            "--labels" => labels_path = Some(value(args, &mut i, a)?.to_string()),
            _ if a.starts_with('-') && a.len() > 1 => bail!("unknown option {a}\n{PREDICT_USAGE}"),
            _ => files.push(a.to_string()),
        }
        i += 1;
    }
    let [test_file, model_file, output_file] = files.as_slice() else {
        bail!("expected TEST_FILE MODEL_FILE OUTPUT_FILE\n{PREDICT_USAGE}");
    };
    let model = read_model_file(Path::new(model_file))?;
    let (x, truth) = if npy {
        let x = read_npy_features(Path::new(test_file))?;
        let truth = match &labels_path {
            Some(p) => Some(
                read_npy_labels(Path::new(p))?
                    .into_iter()
                    .map(f64::from)
                    .collect::<Vec<_>>(),
            ),
            None => None,
        };
        (x, truth)
    } else {
        let sparse = read_libsvm_file(Path::new(test_file))?;
        let width = sparse.max_index().max(model.n_features());
        let x = sparse
            .to_dense(width)
            .with_context(|| format!("reading {test_file}"))?;
        (x, Some(sparse.labels.clone()))
    };
    if let Some(t) = &truth
        && t.len() != x.nrows()
    {
        bail!("{} labels for {} rows", t.len(), x.nrows());
    }
    // Name the file when a feature is NaN or infinite (found by the
    // issue 16 harness: the predictor's error named no file).
    terra_learn::check_finite(x.view()).with_context(|| format!("{test_file}: features"))?;
    if x.ncols() < model.n_features() && npy {
        bail!(
            "{test_file} has {} features but the model uses {}",
            x.ncols(),
            model.n_features()
        );
    }
    let model = model.with_n_features(x.ncols().max(model.n_features()))?;
    let x = if x.ncols() < model.n_features() {
        let mut wide = Array2::zeros((x.nrows(), model.n_features()));
        wide.slice_mut(ndarray::s![.., ..x.ncols()]).assign(&x);
        wide
    } else {
        x
    };
    let file = File::create(output_file).with_context(|| format!("creating {output_file}"))?;
    let mut w = BufWriter::new(file);
    let labels: Vec<i32>;
    if probability {
        if !model.has_probability() {
            bail!(
                "{model_file} has no probability information: train it with -b 1, or predict with -b 0"
            );
        }
        let (l, prob) = model.predict_labels_and_probabilities(x.view())?;
        let names: Vec<String> = model.labels().iter().map(i32::to_string).collect();
        writeln!(w, "labels {}", names.join(" "))?;
        for (label, row) in l.iter().zip(prob.outer_iter()) {
            let ps: Vec<String> = row.iter().map(|p| format!("{p}")).collect();
            writeln!(w, "{label} {}", ps.join(" "))?;
        }
        labels = l;
    } else {
        let dec = model.decision_values(x.view())?;
        labels = model.predict_labels(x.view())?;
        for (label, row) in labels.iter().zip(dec.outer_iter()) {
            if with_decision {
                let ds: Vec<String> = row.iter().map(|d| format!("{d:e}")).collect();
                writeln!(w, "{label} {}", ds.join(" "))?;
            } else {
                writeln!(w, "{label}")?;
            }
        }
    }
    w.flush()
        .with_context(|| format!("writing {output_file}"))?;
    if !quiet {
        if let Some(t) = truth {
            let correct = labels
                .iter()
                .zip(&t)
                .filter(|(p, y)| f64::from(**p) == **y)
                .count();
            println!(
                "Accuracy = {}% ({correct}/{}) (classification)",
                100.0 * correct as f64 / t.len().max(1) as f64,
                t.len()
            );
        }
        eprintln!("predictions written to {output_file}");
    }
    Ok(())
}

#![allow(missing_docs, clippy::unwrap_used)]
use ndarray::Array2;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use terra_core::learn::Fit;
use terra_learn::Dataset;
use terra_learn::svm::{Kernel, SvmParams};
fn main() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let k = 5;
    let mut x = Array2::zeros((k * 400, 9));
    let mut y = vec![];
    for i in 0..k * 400 {
        for j in 0..9 {
            x[[i, j]] = (i / 400 + j) as f64 * 0.1 + rng.random_range(-1.0..1.0);
        }
        y.push((i / 400) as i32);
    }
    let d = Dataset::new(x, y).unwrap();
    let t = std::time::Instant::now();
    let m = SvmParams::c_svc(Kernel::Linear)
        .c(10.0)
        .probability(true)
        .fit(&d)
        .unwrap();
    eprintln!("train {:?}", t.elapsed());
    let test = Array2::from_shape_fn((120_000, 9), |_| rng.random_range(-1.0..1.5));
    for _ in 0..3 {
        let t = std::time::Instant::now();
        let dv = m.decision_values(test.view()).unwrap();
        eprintln!("dec {:?} {}", t.elapsed(), dv.sum());
        let t = std::time::Instant::now();
        let p = m.predict_probabilities(test.view()).unwrap();
        eprintln!("prob {:?} {}", t.elapsed(), p.sum());
    }
}

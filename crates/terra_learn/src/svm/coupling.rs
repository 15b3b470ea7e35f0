//! Wu–Lin–Weng pairwise coupling for `LANES` points at once.
//!
//! LIBSVM's `multiclass_probability` is an iteration with a data-dependent
//! stopping test and many divisions, run once per point. Here the same
//! iteration runs on `LANES` points side by side (one point per SIMD lane),
//! and a lane whose stopping test passes is frozen while the others go on,
//! as if it had left the loop. Every lane executes LIBSVM's operations in
//! LIBSVM's order except that the `2k + 2` divisions by `1 + diff` of each
//! step are one reciprocal and multiplications, and the Platt sigmoids use
//! the vectorized `exp` of the RBF kernel: results differ from LIBSVM's by rounding only (tested: < 1e-12
//! against the one-point-at-a-time port, < 1e-9 against LIBSVM itself).

/// Points per batch.
pub(crate) const LANES: usize = 8;
/// LIBSVM's clip of pairwise probabilities (`svm_predict_probability`).
pub(crate) const MIN_PAIR_PROBABILITY: f64 = 1e-7;

type Lanes = [f64; LANES];

use super::exp::exp_nonpositive_with;

/// LIBSVM's `sigmoid_predict` (with `std`'s `exp`; the batch uses the
/// vectorized one).
#[cfg(test)]
pub(crate) fn sigmoid_predict(decision_value: f64, a: f64, b: f64) -> f64 {
    let f_apb = decision_value * a + b;
    if f_apb >= 0.0 {
        (-f_apb).exp() / (1.0 + (-f_apb).exp())
    } else {
        1.0 / (1.0 + f_apb.exp())
    }
}

/// Scratch space for batches of points with `k` classes.
pub(crate) struct BatchCoupling {
    k: usize,
    r: Vec<Lanes>,
    q: Vec<Lanes>,
    qp: Vec<Lanes>,
    p: Vec<Lanes>,
}

impl BatchCoupling {
    pub(crate) fn new(k: usize) -> Self {
        Self {
            k,
            r: vec![[0.0; LANES]; k * k],
            q: vec![[0.0; LANES]; k * k],
            qp: vec![[0.0; LANES]; k],
            p: vec![[0.0; LANES]; k],
        }
    }

    /// Probabilities of up to `LANES` points: `dec` holds their decision
    /// values (`n_pairs` per point), `out` receives `k` per point.
    pub(crate) fn probabilities(
        &mut self,
        pairs: &[(usize, usize)],
        dec: &[f64],
        a: &[f64],
        b: &[f64],
        out: &mut [f64],
    ) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: AVX-512F is present (checked just above), the only
                // requirement of `probabilities_avx512`.
                #[allow(unsafe_code)]
                unsafe {
                    self.probabilities_avx512(pairs, dec, a, b, out);
                }
                return;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: AVX2 is present (checked just above), the only
                // requirement of `probabilities_avx2`.
                #[allow(unsafe_code)]
                unsafe {
                    self.probabilities_avx2(pairs, dec, a, b, out);
                }
                return;
            }
        }
        self.probabilities_by_k(pairs, dec, a, b, out);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2")]
    fn probabilities_avx512(
        &mut self,
        pairs: &[(usize, usize)],
        dec: &[f64],
        a: &[f64],
        b: &[f64],
        out: &mut [f64],
    ) {
        self.probabilities_by_k(pairs, dec, a, b, out);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn probabilities_avx2(
        &mut self,
        pairs: &[(usize, usize)],
        dec: &[f64],
        a: &[f64],
        b: &[f64],
        out: &mut [f64],
    ) {
        self.probabilities_by_k(pairs, dec, a, b, out);
    }

    /// Compile-time class counts for the common cases (loops unroll and
    /// vectorize); `K = 0` reads the count at run time.
    #[inline(always)]
    fn probabilities_by_k(
        &mut self,
        pairs: &[(usize, usize)],
        dec: &[f64],
        a: &[f64],
        b: &[f64],
        out: &mut [f64],
    ) {
        match self.k {
            2 => self.probabilities_generic::<2>(pairs, dec, a, b, out),
            3 => self.probabilities_generic::<3>(pairs, dec, a, b, out),
            4 => self.probabilities_generic::<4>(pairs, dec, a, b, out),
            5 => self.probabilities_generic::<5>(pairs, dec, a, b, out),
            6 => self.probabilities_generic::<6>(pairs, dec, a, b, out),
            _ => self.probabilities_generic::<0>(pairs, dec, a, b, out),
        }
    }

    // Index loops mirror LIBSVM's multiclass_probability line by line (and
    // fixed-length lane loops are what LLVM vectorizes).
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn probabilities_generic<const K: usize>(
        &mut self,
        pairs: &[(usize, usize)],
        dec: &[f64],
        a: &[f64],
        b: &[f64],
        out: &mut [f64],
    ) {
        let k = if K == 0 { self.k } else { K };
        let n_pairs = pairs.len();
        let rows = out.len() / k;
        let (r, q, qp, p) = (&mut self.r, &mut self.q, &mut self.qp, &mut self.p);
        for (idx, &(i, j)) in pairs.iter().enumerate() {
            // Padding lanes (l >= rows) see a decision value of 0.
            let mut f_apb = [0.0f64; LANES];
            for l in 0..rows {
                f_apb[l] = dec[l * n_pairs + idx];
            }
            for l in 0..LANES {
                f_apb[l] = f_apb[l] * a[idx] + b[idx];
            }
            // LIBSVM's sigmoid_predict, branch-free: both of its branches
            // evaluate exp(-|A f + B|).
            let mut e = [0.0f64; LANES];
            for l in 0..LANES {
                e[l] = exp_nonpositive_with::<false>(-f_apb[l].abs());
            }
            for l in 0..LANES {
                let pr = if f_apb[l] >= 0.0 {
                    e[l] / (1.0 + e[l])
                } else {
                    1.0 / (1.0 + e[l])
                };
                let pr = pr.clamp(MIN_PAIR_PROBABILITY, 1.0 - MIN_PAIR_PROBABILITY);
                r[i * k + j][l] = pr;
                r[j * k + i][l] = 1.0 - pr;
            }
        }
        if k == 2 {
            for l in 0..rows {
                out[l * 2] = r[1][l];
                out[l * 2 + 1] = r[2][l];
            }
            return;
        }
        let max_iter = 100.max(k);
        let eps = 0.005 / k as f64;
        for t in 0..k {
            for l in 0..LANES {
                p[t][l] = 1.0 / k as f64;
                q[t * k + t][l] = 0.0;
            }
            for j in 0..t {
                for l in 0..LANES {
                    q[t * k + t][l] += r[j * k + t][l] * r[j * k + t][l];
                    q[t * k + j][l] = q[j * k + t][l];
                }
            }
            for j in t + 1..k {
                for l in 0..LANES {
                    q[t * k + t][l] += r[j * k + t][l] * r[j * k + t][l];
                    q[t * k + j][l] = -r[j * k + t][l] * r[t * k + j][l];
                }
            }
        }
        let mut active = [true; LANES];
        let mut pqp = [0.0f64; LANES];
        for _ in 0..max_iter {
            pqp = [0.0; LANES];
            for t in 0..k {
                qp[t] = [0.0; LANES];
                for j in 0..k {
                    for l in 0..LANES {
                        qp[t][l] += q[t * k + j][l] * p[j][l];
                    }
                }
                for l in 0..LANES {
                    pqp[l] += p[t][l] * qp[t][l];
                }
            }
            let mut max_error = [0.0f64; LANES];
            for t in 0..k {
                for l in 0..LANES {
                    let error = (qp[t][l] - pqp[l]).abs();
                    if error > max_error[l] {
                        max_error[l] = error;
                    }
                }
            }
            let mut any = false;
            for l in 0..LANES {
                // Once converged a lane stays frozen, as LIBSVM's `break`.
                active[l] =
                    active[l] && max_error[l].partial_cmp(&eps) != Some(std::cmp::Ordering::Less);
                any |= active[l];
            }
            if !any {
                break;
            }
            for t in 0..k {
                let mut diff = [0.0f64; LANES];
                let mut inv = [0.0f64; LANES];
                for l in 0..LANES {
                    diff[l] = (-qp[t][l] + pqp[l]) / q[t * k + t][l];
                    inv[l] = 1.0 / (1.0 + diff[l]);
                }
                for l in 0..LANES {
                    let new_pt = p[t][l] + diff[l];
                    p[t][l] = if active[l] { new_pt } else { p[t][l] };
                    let new_pqp = (pqp[l] + diff[l] * (diff[l] * q[t * k + t][l] + 2.0 * qp[t][l]))
                        * inv[l]
                        * inv[l];
                    pqp[l] = if active[l] { new_pqp } else { pqp[l] };
                }
                for j in 0..k {
                    for l in 0..LANES {
                        let new_qp = (qp[j][l] + diff[l] * q[t * k + j][l]) * inv[l];
                        let new_p = p[j][l] * inv[l];
                        qp[j][l] = if active[l] { new_qp } else { qp[j][l] };
                        p[j][l] = if active[l] { new_p } else { p[j][l] };
                    }
                }
            }
        }
        let _ = pqp;
        for l in 0..rows {
            for t in 0..k {
                out[l * k + t] = p[t][l];
            }
        }
    }
}

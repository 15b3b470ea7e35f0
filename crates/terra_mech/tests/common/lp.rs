//! A small dense two-phase simplex solver (Bland's rule) for tests:
//! minimize `c . x` subject to `A x = b`, `x >= 0`.

/// Outcome of [`solve`].
#[derive(Debug, Clone, PartialEq)]
pub enum LpOutcome {
    /// Optimal objective value and a solution.
    Optimal { value: f64, x: Vec<f64> },
    /// No x >= 0 satisfies A x = b.
    Infeasible,
    /// The objective is unbounded below.
    Unbounded,
}

const EPS: f64 = 1e-11;

/// Pivot the tableau on (row, col).
fn pivot(t: &mut [Vec<f64>], basis: &mut [usize], row: usize, col: usize) {
    let p = t[row][col];
    for v in t[row].iter_mut() {
        *v /= p;
    }
    let pivot_row = t[row].clone();
    for (i, r) in t.iter_mut().enumerate() {
        if i != row {
            let f = r[col];
            if f != 0.0 {
                for (v, pv) in r.iter_mut().zip(&pivot_row) {
                    *v -= f * pv;
                }
            }
        }
    }
    basis[row] = col;
}

/// Run simplex iterations on tableau `t` (last row = reduced costs, last
/// column = rhs) over columns `0..ncols`. Returns false if unbounded.
fn iterate(t: &mut [Vec<f64>], basis: &mut [usize], ncols: usize) -> bool {
    let m = basis.len();
    let rhs = t[0].len() - 1;
    for _ in 0..100_000 {
        // Bland: the lowest-index column with negative reduced cost.
        let Some(col) = (0..ncols).find(|&j| t[m][j] < -EPS) else {
            return true;
        };
        let mut best: Option<(usize, f64)> = None;
        for i in 0..m {
            if t[i][col] > EPS {
                let ratio = t[i][rhs] / t[i][col];
                match best {
                    None => best = Some((i, ratio)),
                    Some((bi, br)) => {
                        if ratio < br - 1e-14 || (ratio <= br + 1e-14 && basis[i] < basis[bi]) {
                            best = Some((i, ratio));
                        }
                    }
                }
            }
        }
        let Some((row, _)) = best else {
            return false;
        };
        pivot(t, basis, row, col);
    }
    true
}

/// Minimize `c . x` s.t. `a x = b`, `x >= 0` (dense rows).
pub fn solve(c: &[f64], a: &[Vec<f64>], b: &[f64]) -> LpOutcome {
    let m = a.len();
    let n = c.len();
    // Tableau columns: n structural, m artificial, rhs.
    let mut t = vec![vec![0.0; n + m + 1]; m + 1];
    for i in 0..m {
        let sign = if b[i] < 0.0 { -1.0 } else { 1.0 };
        for j in 0..n {
            t[i][j] = sign * a[i][j];
        }
        t[i][n + i] = 1.0;
        t[i][n + m] = sign * b[i];
    }
    // Phase 1 objective: sum of artificials, expressed in non-basic terms.
    for i in 0..m {
        for j in 0..=n + m {
            if !(n..n + m).contains(&j) {
                t[m][j] -= t[i][j];
            }
        }
    }
    let mut basis: Vec<usize> = (n..n + m).collect();
    iterate(&mut t, &mut basis, n + m);
    if -t[m][n + m] > 1e-9 * (1.0 + b.iter().map(|v| v.abs()).sum::<f64>()) {
        return LpOutcome::Infeasible;
    }
    // Drive artificial variables out of the basis where possible.
    for i in 0..m {
        if basis[i] >= n {
            if let Some(j) = (0..n).find(|&j| t[i][j].abs() > EPS) {
                pivot(&mut t, &mut basis, i, j);
            }
        }
    }
    // Phase 2: original costs, artificial columns excluded.
    for j in 0..=n + m {
        t[m][j] = if j < n { c[j] } else { 0.0 };
    }
    for i in 0..m {
        let bj = basis[i];
        if bj < n {
            let f = t[m][bj];
            if f != 0.0 {
                let row = t[i].clone();
                for (v, rv) in t[m].iter_mut().zip(&row) {
                    *v -= f * rv;
                }
            }
        }
    }
    if !iterate(&mut t, &mut basis, n) {
        return LpOutcome::Unbounded;
    }
    let mut x = vec![0.0; n];
    for i in 0..m {
        if basis[i] < n {
            x[basis[i]] = t[i][n + m];
        }
    }
    let value = c.iter().zip(&x).map(|(ci, xi)| ci * xi).sum();
    LpOutcome::Optimal { value, x }
}

//! Graded Gauss-Legendre quadrature for the contact-stress integrals.
//!
//! The Bekker normal stress behaves like `(theta1 - theta)^n` at the front
//! edge and like `(theta - theta2)^n` at the rear edge (eqs. 4-5, 4-6),
//! with `n` as small as 0.578: a plain Gauss-Legendre rule converges only
//! algebraically on such end-point singularities. We split the contact at
//! the kink `theta_m` (eq. 4-6) and map each panel with the quintic
//! "smootherstep" `s(u) = 10u^3 - 15u^4 + 6u^5`, whose first two
//! derivatives vanish at both ends. The integrand then behaves like
//! `u^(3n+2)` at the ends, and a 24-point rule is accurate to about 1e-10
//! relative (checked against adaptive Gauss-Kronrod in
//! `tests/forward_accuracy.rs`).

use std::sync::OnceLock;

/// Nodes per panel.
pub(crate) const NODES_PER_PANEL: usize = 24;

/// Graded nodes on [0, 1]: `(s(u_k), s'(u_k) w_k)` pairs.
pub(crate) fn graded_rule() -> &'static [(f64, f64); NODES_PER_PANEL] {
    static RULE: OnceLock<[(f64, f64); NODES_PER_PANEL]> = OnceLock::new();
    RULE.get_or_init(|| {
        let gl = gauss_legendre::<NODES_PER_PANEL>();
        let mut out = [(0.0, 0.0); NODES_PER_PANEL];
        for (slot, (x, w)) in out.iter_mut().zip(gl) {
            let u = 0.5 * (x + 1.0);
            let s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
            let ds = 30.0 * u * u * (1.0 - u) * (1.0 - u);
            *slot = (s, 0.5 * w * ds);
        }
        out
    })
}

/// Gauss-Legendre nodes and weights on [-1, 1] by Newton iteration on the
/// Legendre polynomial (Golub-Welsch accuracy is not needed for N = 24).
pub(crate) fn gauss_legendre<const N: usize>() -> [(f64, f64); N] {
    let mut out = [(0.0, 0.0); N];
    let n = N as f64;
    for (i, slot) in out.iter_mut().enumerate() {
        // Tricomi initial guess for the i-th root (descending order).
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=N {
                let k = k as f64;
                let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            dp = n * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        *slot = (x, w);
    }
    out
}

/// Visit the graded nodes of panel `[a, b]`: calls `f(theta, weight)`.
/// A zero-width panel contributes nothing.
#[inline]
pub(crate) fn for_each_node(a: f64, b: f64, mut f: impl FnMut(f64, f64)) {
    let h = b - a;
    if h == 0.0 {
        return;
    }
    for &(s, w) in graded_rule() {
        f(a + h * s, h * w);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        let rule = gauss_legendre::<8>();
        let sum_w: f64 = rule.iter().map(|(_, w)| w).sum();
        assert!((sum_w - 2.0).abs() < 1e-14);
        let x14: f64 = rule.iter().map(|(x, w)| w * x.powi(14)).sum();
        assert!((x14 - 2.0 / 15.0).abs() < 1e-14);
    }

    #[test]
    fn graded_rule_handles_endpoint_singularity() {
        // int_0^1 x^0.578 dx = 1/1.578
        let mut sum = 0.0;
        for_each_node(0.0, 1.0, |x, w| sum += w * x.powf(0.578));
        assert!((sum - 1.0 / 1.578).abs() < 1e-10, "{sum}");
        let mut sum = 0.0;
        for_each_node(0.0, 1.0, |x, w| sum += w * (1.0 - x).powf(0.578));
        assert!((sum - 1.0 / 1.578).abs() < 1e-10, "{sum}");
    }
}

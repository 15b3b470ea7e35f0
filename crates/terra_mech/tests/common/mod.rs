//! Independent reference implementation of the Bekker model for tests:
//! the stresses of eqs. 4-5 to 4-9 written out again from the thesis and
//! integrated by adaptive Gauss-Kronrod (7-15) quadrature, with the
//! equilibrium found by plain bisection. Shares no code with the crate.
#![allow(
    dead_code,
    clippy::excessive_precision,
    clippy::needless_range_loop,
    clippy::collapsible_if
)]

pub mod lp;

use terra_mech::{BekkerParams, WheelGeometry};

/// Gauss-Kronrod 7-15 nodes (positive half, with 0) and weights.
const XGK: [f64; 8] = [
    0.991455371120812639206854697526329,
    0.949107912342758524526189684047851,
    0.864864423359769072789712788640926,
    0.741531185599394439863864773280788,
    0.586087235467691130294144845693013,
    0.405845151377397166906606412076961,
    0.207784955007898467600689403773245,
    0.000000000000000000000000000000000,
];
const WGK: [f64; 8] = [
    0.022935322010529224963732008058970,
    0.063092092629978553290700663189204,
    0.104790010322250183839876322541518,
    0.140653259715525918745189590510238,
    0.169004726639267902826583426598550,
    0.190350578064785409913256402421014,
    0.204432940075298892414161999234649,
    0.209482141084727828012999174891714,
];
const WG: [f64; 4] = [
    0.129484966168869693270611432679082,
    0.279705391489276667901467771423780,
    0.381830050505118944950369775488975,
    0.417959183673469387755102040816327,
];

fn gk15(f: &dyn Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    let c = 0.5 * (a + b);
    let h = 0.5 * (b - a);
    let fc = f(c);
    let mut k = WGK[7] * fc;
    let mut g = WG[3] * fc;
    for j in 0..7 {
        let x = h * XGK[j];
        let s = f(c - x) + f(c + x);
        k += WGK[j] * s;
        if j % 2 == 1 {
            g += WG[j / 2] * s;
        }
    }
    (k * h, ((k - g) * h).abs())
}

/// Globally adaptive Gauss-Kronrod integral of `f` over [a, b] (QAG
/// style: always bisect the interval with the largest error estimate) to a
/// relative tolerance `rel_tol` on the total.
pub fn adaptive(f: &dyn Fn(f64) -> f64, a: f64, b: f64, rel_tol: f64) -> f64 {
    if a == b {
        return 0.0;
    }
    let (v, e) = gk15(f, a, b);
    let mut parts = vec![(a, b, v, e)];
    for _ in 0..5000 {
        let total: f64 = parts.iter().map(|p| p.2).sum();
        let err: f64 = parts.iter().map(|p| p.3).sum();
        if err <= rel_tol * total.abs() + 1e-300 {
            break;
        }
        let (idx, _) =
            parts.iter().enumerate().fold(
                (0, -1.0),
                |best, (i, p)| if p.3 > best.1 { (i, p.3) } else { best },
            );
        let (pa, pb, _, _) = parts.swap_remove(idx);
        let m = 0.5 * (pa + pb);
        let (v1, e1) = gk15(f, pa, m);
        let (v2, e2) = gk15(f, m, pb);
        parts.push((pa, m, v1, e1));
        parts.push((m, pb, v2, e2));
    }
    // Sum small-to-large for round-off.
    let mut vals: Vec<f64> = parts.iter().map(|p| p.2).collect();
    vals.sort_by(|x, y| x.abs().total_cmp(&y.abs()));
    vals.iter().sum()
}

/// Reference net forces (W, DP, T) for the Bekker model, eqs. 4-2 to 4-9.
pub fn reference_forces(
    p: &BekkerParams,
    wheel: &WheelGeometry,
    slip: f64,
    theta1: f64,
    theta2: f64,
) -> (f64, f64, f64) {
    let r = wheel.radius_m;
    let b = wheel.width_m;
    let theta_m = (p.c1 + p.c2 * slip) * theta1; // eq. 4-7
    let sigma = |t: f64| {
        // eq. 4-6
        let ts = if t >= theta_m {
            t
        } else {
            theta1 - (theta1 - theta_m) / (theta_m - theta2) * (t - theta2)
        };
        let d = r * ts.cos() - r * theta1.cos();
        if d <= 0.0 {
            0.0
        } else {
            p.k_pa_per_m_n * d.powf(p.n)
        } // eq. 4-5
    };
    let tau = |t: f64| {
        let j = r * (theta1 - t - (1.0 - slip) * (theta1.sin() - t.sin())); // eq. 4-9
        (p.cohesion_pa + sigma(t) * p.friction_angle_rad.tan())
            * (1.0 - (-j / p.shear_modulus_m).exp()) // eq. 4-8
    };
    let tol = 1e-12;
    let int = |f: &dyn Fn(f64) -> f64| {
        adaptive(f, theta2, theta_m, tol) + adaptive(f, theta_m, theta1, tol)
    };
    let w = r * b * int(&|t| sigma(t) * t.cos()) + r * b * int(&|t| tau(t) * t.sin()); // eq. 4-2
    let dp = r * b * int(&|t| tau(t) * t.cos()) - r * b * int(&|t| sigma(t) * t.sin()); // eq. 4-3
    let torque = r * r * b * int(&tau); // eq. 4-4
    (w, dp, torque)
}

/// Reference equilibrium: bisection on theta1 with theta2 = factor * theta1,
/// inside the bracket `[lo, hi]` (checked to contain a sign change).
/// Returns (theta1, W, DP, T).
pub fn reference_equilibrium(
    p: &BekkerParams,
    wheel: &WheelGeometry,
    load_n: f64,
    slip: f64,
    factor: f64,
    bracket: (f64, f64),
) -> Option<(f64, f64, f64, f64)> {
    let w_at = |t1: f64| reference_forces(p, wheel, slip, t1, factor * t1).0;
    let (mut lo, mut hi) = bracket;
    if !(w_at(lo) < load_n && w_at(hi) >= load_n) {
        return None;
    }
    for _ in 0..48 {
        let m = 0.5 * (lo + hi);
        if w_at(m) < load_n {
            lo = m;
        } else {
            hi = m;
        }
    }
    let t1 = 0.5 * (lo + hi);
    let (w, dp, t) = reference_forces(p, wheel, slip, t1, factor * t1);
    Some((t1, w, dp, t))
}

//! Analytic derivatives of the contact-stress integrals (for the bound
//! optimizers' gradients).
//!
//! Each panel of the quadrature is written in its own unit coordinate
//! `s` in [0, 1]: rear `theta = theta2 + (theta_m - theta2) s`, whose
//! eq. 4-6 argument is `theta* = theta1 - (theta1 - theta_m) s`, and front
//! `theta = theta_m + (theta1 - theta_m) s` with `theta* = theta`. In
//! these coordinates the integrals are integrals over fixed intervals, so
//! their derivatives with respect to n, K, theta_m and theta2 are the
//! integrals of the derivatives of the integrands (the panel-length
//! Jacobian included); no boundary terms arise, and the differentiated
//! integrands keep the `s^n` end-point behaviour the graded rule handles
//! (`dS/dtheta_m` carries a factor `s` or `1 - s` that cancels the
//! `defl^(n-1)` singularity).

use crate::bekker::{ContactIntegrals, StressModel};
use crate::quadrature::graded_rule;

/// Derivatives of [`ContactIntegrals`] with theta1 fixed.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct IntegralTangents {
    /// d/dn (sinkage exponent).
    pub n: ContactIntegrals,
    /// d/dK (shear modulus).
    pub shear_modulus: ContactIntegrals,
    /// d/dtheta_m.
    pub theta_m: ContactIntegrals,
    /// d/dtheta2.
    pub theta2: ContactIntegrals,
}

/// Integrand values at one node.
#[derive(Clone, Copy)]
struct Point {
    s: f64,
    e: f64,
    c: f64,
    sn: f64,
}

/// Directional derivatives at one node: weight, S, E, cos, sin.
#[derive(Clone, Copy, Default)]
struct Dir {
    w: f64,
    s: f64,
    e: f64,
    c: f64,
    sn: f64,
}

#[inline]
fn add(acc: &mut ContactIntegrals, w: f64, p: Point) {
    let ws = w * p.s;
    let we = w * p.e;
    acc.s_cos += ws * p.c;
    acc.s_sin += ws * p.sn;
    acc.se += ws * p.e;
    acc.se_cos += ws * p.e * p.c;
    acc.se_sin += ws * p.e * p.sn;
    acc.e += we;
    acc.e_cos += we * p.c;
    acc.e_sin += we * p.sn;
}

/// Add the derivative of `w * F(p)` for every integrand F, along `d`.
#[inline]
/// What every node adds alike in both panels: its value, and its tangents
/// along the sinkage exponent `n` and the shear modulus `K`.
fn add_value_and_soil_tangents(
    acc: &mut ContactIntegrals,
    tan: &mut IntegralTangents,
    w: f64,
    p: Point,
    ln_defl: f64,
    de_dk: f64,
) {
    add(acc, w, p);
    let along_n = Dir {
        s: p.s * ln_defl,
        ..Dir::default()
    };
    add_tangent(&mut tan.n, w, p, along_n);
    let along_k = Dir {
        e: de_dk,
        ..Dir::default()
    };
    add_tangent(&mut tan.shear_modulus, w, p, along_k);
}

fn add_tangent(acc: &mut ContactIntegrals, w: f64, p: Point, d: Dir) {
    let Point { s, e, c, sn } = p;
    acc.s_cos += d.w * s * c + w * (d.s * c + s * d.c);
    acc.s_sin += d.w * s * sn + w * (d.s * sn + s * d.sn);
    acc.se += d.w * s * e + w * (d.s * e + s * d.e);
    acc.se_cos += d.w * s * e * c + w * (d.s * e * c + s * d.e * c + s * e * d.c);
    acc.se_sin += d.w * s * e * sn + w * (d.s * e * sn + s * d.e * sn + s * e * d.sn);
    acc.e += d.w * e + w * d.e;
    acc.e_cos += d.w * e * c + w * (d.e * c + e * d.c);
    acc.e_sin += d.w * e * sn + w * (d.e * sn + e * d.sn);
}

impl StressModel {
    /// The unit-shape integrals (as [`StressModel::integrals`]) and their
    /// derivatives with respect to n, K, theta_m and theta2 at fixed
    /// theta1. theta_m is taken as `theta_m_ratio * theta1` clamped to
    /// `[theta2, theta1]`, as in the integrals.
    pub(crate) fn integrals_with_tangents(
        &self,
        theta1: f64,
        theta2: f64,
    ) -> (ContactIntegrals, IntegralTangents) {
        let mut acc = ContactIntegrals::default();
        let mut tan = IntegralTangents::default();
        if theta1 <= theta2 {
            return (acc, tan);
        }
        let theta_m = (self.theta_m_ratio * theta1).clamp(theta2, theta1);
        let r = self.r_normal_m;
        let rs = self.r_shear_m;
        let (sin1, cos1) = theta1.sin_cos();
        let n = self.n;
        let kk = self.shear_modulus_m;
        let one_minus_i = 1.0 - self.slip;
        // Node values and the pieces every derivative shares.
        let node = |theta: f64, arg: f64| {
            let (sn, c) = theta.sin_cos();
            let defl = (r * (arg.cos() - cos1)).max(0.0);
            let (s, ln_defl) = if defl > 0.0 {
                (defl.powf(n), defl.ln())
            } else {
                (0.0, 0.0)
            };
            // n defl^(n-1) r: dS/d(cos theta*)
            let ds_dcos = if defl > 0.0 { n * s / defl * r } else { 0.0 };
            let j = rs * (theta1 - theta - one_minus_i * (sin1 - sn));
            let x = -j.abs() / kk;
            let m = -x.exp_m1();
            let em = 1.0 - m; // exp(-|j|/K)
            let e = if j < 0.0 { -m } else { m };
            let de_dj = em / kk;
            let de_dk = -em * j / (kk * kk);
            let dj_dtheta = rs * (-1.0 + one_minus_i * c);
            (
                Point { s, e, c, sn },
                ln_defl,
                ds_dcos,
                de_dj,
                de_dk,
                dj_dtheta,
            )
        };
        let rule = graded_rule();
        // Rear panel.
        let h_rear = theta_m - theta2;
        if h_rear > 0.0 {
            for &(u, wu) in rule {
                let theta = theta2 + h_rear * u;
                let arg = theta1 - (theta1 - theta_m) * u;
                let (p, ln_defl, ds_dcos, de_dj, de_dk, dj_dth) = node(theta, arg);
                let w = h_rear * wu;
                add_value_and_soil_tangents(&mut acc, &mut tan, w, p, ln_defl, de_dk);
                // theta_m: dtheta = u, dh = +1, d(theta*) = u.
                let dth = u;
                add_tangent(
                    &mut tan.theta_m,
                    w,
                    p,
                    Dir {
                        w: wu,
                        s: ds_dcos * (-arg.sin()) * u,
                        e: de_dj * dj_dth * dth,
                        c: -p.sn * dth,
                        sn: p.c * dth,
                    },
                );
                // theta2: dtheta = 1 - u, dh = -1, theta* unchanged.
                let dth = 1.0 - u;
                add_tangent(
                    &mut tan.theta2,
                    w,
                    p,
                    Dir {
                        w: -wu,
                        s: 0.0,
                        e: de_dj * dj_dth * dth,
                        c: -p.sn * dth,
                        sn: p.c * dth,
                    },
                );
            }
        }
        // Front panel (independent of theta2).
        let h_front = theta1 - theta_m;
        if h_front > 0.0 {
            for &(u, wu) in rule {
                let theta = theta_m + h_front * u;
                let (p, ln_defl, ds_dcos, de_dj, de_dk, dj_dth) = node(theta, theta);
                let w = h_front * wu;
                add_value_and_soil_tangents(&mut acc, &mut tan, w, p, ln_defl, de_dk);
                // theta_m: dtheta = 1 - u, dh = -1, theta* = theta.
                let dth = 1.0 - u;
                add_tangent(
                    &mut tan.theta_m,
                    w,
                    p,
                    Dir {
                        w: -wu,
                        s: ds_dcos * (-p.sn) * dth,
                        e: de_dj * dj_dth * dth,
                        c: -p.sn * dth,
                        sn: p.c * dth,
                    },
                );
            }
        }
        (acc, tan)
    }
}

#[cfg(test)]
mod tests {
    use crate::bekker::{ContactIntegrals, StressModel};
    use crate::geometry::TORTOISE_WHEEL;
    use crate::params::BekkerParams;

    fn as_array(i: &ContactIntegrals) -> [f64; 8] {
        [
            i.s_cos, i.s_sin, i.se, i.se_cos, i.se_sin, i.e, i.e_cos, i.e_sin,
        ]
    }

    #[test]
    fn tangents_match_central_differences() {
        let p = BekkerParams {
            n: 0.7,
            ..BekkerParams::table_4_2_centre()
        };
        for (slip, theta1, f) in [(0.5, 0.4, 0.3), (0.2, 0.9, 1.0), (0.67, 0.15, 0.0)] {
            let m = StressModel::bekker(&p, &TORTOISE_WHEEL, slip);
            let theta2 = -f * theta1;
            let (base, tan) = m.integrals_with_tangents(theta1, theta2);
            let plain = m.integrals(theta1, theta2);
            for (a, b) in as_array(&base).iter().zip(as_array(&plain)) {
                assert!((a - b).abs() <= 1e-12 * b.abs().max(1e-12), "{a} vs {b}");
            }
            let h = 1e-6;
            let fd = |g: &dyn Fn(f64) -> ContactIntegrals| {
                let (hi, lo) = (as_array(&g(h)), as_array(&g(-h)));
                let mut out = [0.0; 8];
                for k in 0..8 {
                    out[k] = (hi[k] - lo[k]) / (2.0 * h);
                }
                out
            };
            let dn = fd(&|d| StressModel { n: m.n + d, ..m }.integrals(theta1, theta2));
            let dk = fd(&|d| {
                StressModel {
                    shear_modulus_m: m.shear_modulus_m + d,
                    ..m
                }
                .integrals(theta1, theta2)
            });
            let dtm = fd(&|d| {
                StressModel {
                    theta_m_ratio: m.theta_m_ratio + d / theta1,
                    ..m
                }
                .integrals(theta1, theta2)
            });
            let mut checks = vec![
                (dn, tan.n, "n"),
                (dk, tan.shear_modulus, "K"),
                (dtm, tan.theta_m, "theta_m"),
            ];
            if f > 0.0 && f < 1.0 {
                let dt2 = fd(&|d| m.integrals(theta1, theta2 + d));
                checks.push((dt2, tan.theta2, "theta2"));
            }
            for (num, ana, name) in checks {
                for (k, (a, b)) in as_array(&ana).iter().zip(num).enumerate() {
                    let scale = as_array(&base)[k].abs().max(1e-9);
                    assert!(
                        (a - b).abs() <= 2e-5 * scale + 1e-7 * b.abs(),
                        "d/d{name} term {k} at slip {slip}, theta1 {theta1}: analytic {a} vs FD {b}"
                    );
                }
            }
        }
    }
}

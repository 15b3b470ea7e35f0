//! True soil of a patch: class parameters with per-patch scatter, the
//! `terra_mech` truth wheel model built from them, and steady-state tables.
//!
//! **Truth side.** Nothing here is visible to the sensors except through
//! the wheel physics.

use std::collections::BTreeMap;

use terra_core::TerrainClass;
use terra_mech::{
    BekkerParams, RearAngleRule, RockContact, SoilContact, StickSlip, TruthWheelModel,
    WheelGeometry, WheelTerrainModel,
};
use terra_truth::SoilParameters;

use crate::error::{Result, SimError};
use crate::scenario::{ClassSpec, ContactKind};

#[cfg(test)]
mod published;

/// Number of independent scatter draws per patch.
pub(crate) const SCATTER_DIMS: usize = 6;

/// Standard-normal scatter draws of one patch, shared by every class that
/// occurs in it (so a patch's "compaction" is one quantity).
pub(crate) type PatchScatter = [f64; SCATTER_DIMS];

/// The true soil of one (patch, class) pair.
#[derive(Debug, Clone)]
pub(crate) struct TrueSoil {
    /// The class.
    pub class: TerrainClass,
    /// The `terra_mech` truth model.
    pub model: TruthWheelModel,
    /// Rigid contact?
    pub rigid: bool,
    /// The same, as written to `truth/patches.json`.
    pub params: SoilParameters,
}

/// Build the true soil of `spec` under the scatter `z` for a wheel of width `wheel_width_m`.
pub(crate) fn true_soil(spec: &ClassSpec, z: &PatchScatter, wheel_width_m: f64) -> TrueSoil {
    let s = &spec.soil;
    let cv = s.scatter;
    let lognormal = |i: usize| (cv * z[i]).exp();
    let kc_pa = s.kc_kpa * 1e3 * lognormal(0);
    let kphi_pa = s.kphi_kpa * 1e3 * lognormal(0);
    let n = (s.n * (1.0 + 0.2 * cv * z[1])).clamp(0.2, 3.0);
    let cohesion_pa = s.cohesion_kpa * 1e3 * lognormal(2);
    let phi_deg = (s.friction_angle_deg + 10.0 * cv * z[3]).clamp(1.0, 55.0);
    let shear_k_m = s.shear_modulus_m * lognormal(4);
    let mu_k = s.friction_kinetic * lognormal(5);
    let mut extra = BTreeMap::new();
    let rigid = s.contact == ContactKind::Rigid;
    let model = if rigid {
        extra.insert("rigid_contact".to_string(), 1.0);
        extra.insert("friction_kinetic".to_string(), mu_k);
        extra.insert("grouser_interlock".to_string(), s.grouser_interlock);
        extra.insert("static_friction_ratio".to_string(), s.static_friction_ratio);
        extra.insert("slip_saturation".to_string(), s.slip_saturation);
        extra.insert("rolling_resistance".to_string(), s.rolling_resistance);
        TruthWheelModel::Rock(RockContact {
            friction_coefficient: mu_k,
            grouser_interlock_coefficient: s.grouser_interlock,
            rolling_resistance_coefficient: s.rolling_resistance,
            slip_saturation: s.slip_saturation,
            stick_slip: Some(StickSlip {
                static_friction_ratio: s.static_friction_ratio,
                tangential_stiffness_n_per_m: 2.0e4,
                stribeck_speed_m_per_s: 0.005,
            }),
        })
    } else {
        extra.insert("slip_sinkage".to_string(), s.slip_sinkage);
        extra.insert(
            "grouser_shear_efficiency".to_string(),
            s.grouser_shear_efficiency,
        );
        extra.insert("c1".to_string(), s.c1);
        extra.insert("c2".to_string(), s.c2);
        TruthWheelModel::Soil(SoilContact {
            bekker: BekkerParams {
                k_pa_per_m_n: kc_pa / wheel_width_m + kphi_pa,
                n,
                c1: s.c1,
                c2: s.c2,
                cohesion_pa,
                friction_angle_rad: phi_deg.to_radians(),
                shear_modulus_m: shear_k_m,
            },
            rear_angle: RearAngleRule::Mirror,
            slip_sinkage_coefficient: s.slip_sinkage,
            grouser_shear_efficiency: s.grouser_shear_efficiency,
        })
    };
    let params = SoilParameters {
        cohesion_pa: if rigid { 0.0 } else { cohesion_pa },
        friction_angle_rad: if rigid {
            mu_k.atan()
        } else {
            phi_deg.to_radians()
        },
        sinkage_exponent: if rigid { 0.0 } else { n },
        k_c: if rigid { 0.0 } else { kc_pa },
        k_phi: if rigid { 0.0 } else { kphi_pa },
        shear_modulus_m: if rigid { 0.0 } else { shear_k_m },
        density_kg_m3: None,
        extra,
    };
    TrueSoil {
        class: spec.name,
        model,
        rigid,
        params,
    }
}

/// The steady state the sim needs from the truth model.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Steady {
    /// Motor torque, N m.
    pub torque_nm: f64,
    /// Drawbar pull, N.
    pub drawbar_pull_n: f64,
    /// Sinkage, m.
    pub sinkage_m: f64,
}

/// Slips at which [`SteadyTable`] is tabulated.
const TABLE_SLIPS: [f64; 17] = [
    -0.3, -0.1, 0.0, 0.03, 0.07, 0.12, 0.2, 0.28, 0.36, 0.45, 0.55, 0.65, 0.72, 0.8, 0.88, 0.95,
    1.0,
];
/// Loads, as multiples of the nominal load, at which the table is evaluated.
const TABLE_LOADS: [f64; 3] = [0.5, 1.0, 1.6];

/// Steady state of one soil tabulated over slip and load, interpolated
/// bilinearly: the truth model is a root solve plus quadrature, too slow to
/// call at the 427 Hz physics rate.
#[derive(Debug, Clone)]
pub(crate) struct SteadyTable {
    nominal_load_n: f64,
    values: Vec<Steady>, // [load][slip]
}

impl SteadyTable {
    /// Tabulate `soil` for `wheel` around `nominal_load_n`.
    pub(crate) fn new(soil: &TrueSoil, wheel: &WheelGeometry, nominal_load_n: f64) -> Result<Self> {
        let ns = TABLE_SLIPS.len();
        let mut cells: Vec<Option<Steady>> = Vec::with_capacity(TABLE_LOADS.len() * ns);
        let mut first_error = None;
        for lf in TABLE_LOADS {
            for s in TABLE_SLIPS {
                match steady_state(soil, wheel, nominal_load_n * lf, s) {
                    Ok(v) => cells.push(Some(v)),
                    Err(e) => {
                        first_error.get_or_insert(e);
                        cells.push(None);
                    }
                }
            }
        }
        // A soft soil may not carry the heaviest tabulated load (or high
        // slip-sinkage): the wheel is then sunk to its axle, so reuse the
        // lighter load's state with forces scaled by the load ratio, or the
        // previous slip's state.
        for l in 0..TABLE_LOADS.len() {
            for k in 0..ns {
                if cells[l * ns + k].is_some() {
                    continue;
                }
                let from_lighter = (0..l).rev().find_map(|m| {
                    cells[m * ns + k].map(|v| {
                        let ratio = TABLE_LOADS[l] / TABLE_LOADS[m];
                        Steady {
                            torque_nm: v.torque_nm * ratio,
                            drawbar_pull_n: v.drawbar_pull_n * ratio,
                            sinkage_m: v.sinkage_m,
                        }
                    })
                });
                let from_slower = (0..k).rev().find_map(|j| cells[l * ns + j]);
                cells[l * ns + k] = from_lighter.or(from_slower);
            }
        }
        let mut values = Vec::with_capacity(cells.len());
        for c in cells {
            match c {
                Some(v) => values.push(v),
                // No load and no lower slip worked: the soil carries nothing.
                None => {
                    return Err(first_error
                        .take()
                        .unwrap_or_else(|| SimError::Log("steady-state table incomplete".into())));
                }
            }
        }
        Ok(SteadyTable {
            nominal_load_n,
            values,
        })
    }

    /// Interpolated steady state at `load_n` and `slip` (clamped to the table).
    pub(crate) fn at(&self, load_n: f64, slip: f64) -> Steady {
        let (li, lt) = bracket(&TABLE_LOADS, load_n / self.nominal_load_n);
        let (si, st) = bracket(&TABLE_SLIPS, slip);
        let ns = TABLE_SLIPS.len();
        let v = |l: usize, s: usize| self.values[l * ns + s];
        let lerp = |a: Steady, b: Steady, t: f64| Steady {
            torque_nm: a.torque_nm + (b.torque_nm - a.torque_nm) * t,
            drawbar_pull_n: a.drawbar_pull_n + (b.drawbar_pull_n - a.drawbar_pull_n) * t,
            sinkage_m: a.sinkage_m + (b.sinkage_m - a.sinkage_m) * t,
        };
        let lo = lerp(v(li, si), v(li, si + 1), st);
        let hi = lerp(v(li + 1, si), v(li + 1, si + 1), st);
        let mut out = lerp(lo, hi, lt);
        // Loads beyond the table: scale forces linearly (friction-like), keep sinkage.
        let ratio = load_n / self.nominal_load_n;
        let edge = if ratio > TABLE_LOADS[2] {
            ratio / TABLE_LOADS[2]
        } else if ratio < TABLE_LOADS[0] {
            (ratio / TABLE_LOADS[0]).max(0.0)
        } else {
            1.0
        };
        out.torque_nm *= edge;
        out.drawbar_pull_n *= edge;
        out
    }

    /// The smallest tabulated slip at which DP/W reaches `dpw` at the
    /// nominal load (the slip a driven wheel settles at when it must
    /// deliver that much pull); 0.3 when never reached.
    pub(crate) fn slip_for_dpw(&self, dpw: f64) -> f64 {
        let ns = TABLE_SLIPS.len();
        let row = &self.values[ns..2 * ns];
        let target = dpw * self.nominal_load_n;
        for k in 2..ns - 1 {
            let (a, b) = (row[k].drawbar_pull_n, row[k + 1].drawbar_pull_n);
            if a >= target {
                return TABLE_SLIPS[k];
            }
            if b >= target && b > a {
                return TABLE_SLIPS[k]
                    + (target - a) / (b - a) * (TABLE_SLIPS[k + 1] - TABLE_SLIPS[k]);
            }
        }
        0.3
    }
}

/// Index `i` and fraction `t` with `xs[i] <= x <= xs[i+1]` (clamped).
fn bracket(xs: &[f64], x: f64) -> (usize, f64) {
    let last = xs.len() - 2;
    let mut i = 0;
    while i < last && x > xs[i + 1] {
        i += 1;
    }
    let t = ((x - xs[i]) / (xs[i + 1] - xs[i])).clamp(0.0, 1.0);
    (i, t)
}

/// One steady-state evaluation of the truth model. A soil too weak to
/// carry the load (a weak per-patch scatter draw) sinks the wheel as far
/// as it goes: the state at the largest load it carries, with forces scaled
/// up to the requested load.
pub(crate) fn steady_state(
    soil: &TrueSoil,
    wheel: &WheelGeometry,
    load_n: f64,
    slip: f64,
) -> Result<Steady> {
    let slip = slip.clamp(-1.0, 1.0);
    let mut first_error = None;
    for fraction in [1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3] {
        match soil.model.wheel_state(wheel, load_n * fraction, slip) {
            Ok(s) => {
                let scale = 1.0 / fraction;
                return Ok(Steady {
                    torque_nm: s.torque_nm * scale,
                    drawbar_pull_n: s.drawbar_pull_n * scale,
                    sinkage_m: s.sinkage_m,
                });
            }
            Err(e) => {
                first_error.get_or_insert(e);
            }
        }
    }
    let message = first_error.map_or_else(|| "no steady state".to_string(), |e| e.to_string());
    Err(SimError::WheelModel {
        class: soil.class.to_string(),
        message,
    })
}

/// True DP/W at the truth slips (0.33, 0.5, 0.67).
pub(crate) fn true_dpw(soil: &TrueSoil, wheel: &WheelGeometry, load_n: f64) -> Result<[f64; 3]> {
    let mut out = [0.0; 3];
    for (o, s) in out.iter_mut().zip(terra_truth::TRUTH_SLIPS) {
        *o = steady_state(soil, wheel, load_n, s)?.drawbar_pull_n / load_n;
    }
    Ok(out)
}

/// Whether the soil's Bekker parameters lie in the Table 4-2 box (`None` for rigid contact).
pub fn in_table_4_2_box(spec: &ClassSpec, wheel_width_m: f64) -> Option<bool> {
    let soil = true_soil(spec, &[0.0; SCATTER_DIMS], wheel_width_m);
    match soil.model {
        TruthWheelModel::Soil(s) => Some(terra_mech::TABLE_4_2_BOX.contains(&s.bekker)),
        TruthWheelModel::Rock(_) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Scenario;

    #[test]
    fn some_builtin_terrains_lie_outside_table_4_2() -> Result<()> {
        let mut outside = Vec::new();
        for name in ["beach", "testbed", "mars"] {
            let s = Scenario::builtin(name)?;
            let b = s
                .testbed
                .as_ref()
                .map_or(s.rover.wheel_width_m, |t| t.wheel_width_m);
            for c in &s.classes {
                if in_table_4_2_box(c, b) == Some(false) {
                    outside.push(c.name);
                }
            }
        }
        for c in [
            TerrainClass::BeachGrass,
            TerrainClass::Drift,
            TerrainClass::ModelingClay,
        ] {
            assert!(
                outside.contains(&c),
                "{c} should be outside the box: {outside:?}"
            );
        }
        // Bentonite and orange sand took Wong's dry-sand pressure-sinkage
        // (issue 13): inside the box now, like the beach sand.
        for c in [
            TerrainClass::Sand,
            TerrainClass::Bentonite,
            TerrainClass::OrangeSand,
        ] {
            assert!(!outside.contains(&c), "{c} should be inside the box");
        }
        Ok(())
    }

    #[test]
    fn beach_physics_orders_the_classes_as_4_4_2() -> Result<()> {
        // Fig. 4-16: DP/W highest on rock, lowest on beach grass, sand between;
        // grass is the most compressible.
        let s = Scenario::builtin("beach")?;
        let wheel = terra_mech::TORTOISE_WHEEL;
        let state = |c: TerrainClass, slip: f64| -> Result<Steady> {
            let spec = s.class(c).ok_or(SimError::Log(format!("no {c}")))?;
            steady_state(
                &true_soil(spec, &[0.0; SCATTER_DIMS], 0.051),
                &wheel,
                29.4,
                slip,
            )
        };
        let (rock, sand, grass) = (
            state(TerrainClass::Rock, 0.5)?,
            state(TerrainClass::Sand, 0.5)?,
            state(TerrainClass::BeachGrass, 0.5)?,
        );
        assert!(
            rock.drawbar_pull_n > sand.drawbar_pull_n && sand.drawbar_pull_n > grass.drawbar_pull_n
        );
        assert!(grass.sinkage_m > sand.sinkage_m && sand.sinkage_m > rock.sinkage_m);
        assert_eq!(rock.sinkage_m, 0.0);
        // Slip-sinkage and shear mobilisation: more slip, deeper and harder.
        let low = state(TerrainClass::Sand, 0.1)?;
        assert!(sand.sinkage_m > low.sinkage_m && sand.torque_nm > low.torque_nm);
        Ok(())
    }

    #[test]
    fn table_interpolates_the_model() -> Result<()> {
        let s = Scenario::builtin("beach")?;
        let spec = s
            .class(TerrainClass::Sand)
            .ok_or(SimError::Log("no sand".into()))?;
        let soil = true_soil(spec, &[0.0; SCATTER_DIMS], 0.051);
        let wheel = terra_mech::TORTOISE_WHEEL;
        let table = SteadyTable::new(&soil, &wheel, 29.4)?;
        let direct = steady_state(&soil, &wheel, 29.4, 0.5)?;
        let interp = table.at(29.4, 0.5);
        assert!((direct.torque_nm - interp.torque_nm).abs() < 0.05 * direct.torque_nm.abs() + 0.01);
        assert!(table.at(29.4, 0.67).drawbar_pull_n > table.at(29.4, 0.05).drawbar_pull_n);
        Ok(())
    }
}

#[cfg(test)]
mod sinkage_against_published_values {
    //! Issue 13, item 7: every built-in testbed soil's static and slip
    //! sinkage at its testbed loads against published values
    //! ([`super::published`]).
    use super::published::{
        CLAYS, DRY_LOAMS, DRY_SANDS, MEASURED_LOOSE_GRANULAR_LOAD_N, MEASURED_LOOSE_GRANULAR_MM,
        WET_LOAMS, WongSet, lyasko_ratio,
    };
    use super::*;
    use crate::Scenario;
    use terra_mech::BekkerModel;

    /// Slips of the check: the testbed's high slips run 0.2-0.5 (4.3.1).
    const SLIPS: [f64; 2] = [0.3, 0.5];
    /// Round-off allowance at a family's edges (the same solver computes both).
    const EDGE: f64 = 1.02;

    fn family(class: TerrainClass) -> &'static [WongSet] {
        match class {
            TerrainClass::OrangeSand | TerrainClass::Bentonite => &DRY_SANDS,
            TerrainClass::DryTopsoil => &DRY_LOAMS,
            TerrainClass::WetTopsoil => &WET_LOAMS,
            TerrainClass::ModelingClay => &CLAYS,
            other => panic!("no published family for testbed soil {other}"),
        }
    }

    /// Static sinkage range (m) of a family's Wong sets under `wheel` at
    /// `load_n`, and the set that sinks deepest. Each set keeps the soil's
    /// own c1, c2 and K (which barely move the static sinkage); sets that
    /// cannot carry the load are skipped.
    fn published_static_range(
        sets: &[WongSet],
        own: &BekkerParams,
        wheel: &WheelGeometry,
        load_n: f64,
    ) -> (f64, f64, &'static str) {
        let (mut lo, mut hi, mut deepest) = (f64::INFINITY, 0.0f64, "");
        for w in sets {
            let p = BekkerParams {
                k_pa_per_m_n: (w.kc_kn / wheel.width_m + w.kphi_kn) * 1e3,
                n: w.n,
                cohesion_pa: w.cohesion_kpa * 1e3,
                friction_angle_rad: w.phi_deg.to_radians(),
                ..*own
            };
            if let Ok(s) = BekkerModel::new(p).wheel_state(wheel, load_n, 0.0) {
                lo = lo.min(s.sinkage_m);
                if s.sinkage_m > hi {
                    hi = s.sinkage_m;
                    deepest = w.name;
                }
            }
        }
        (lo, hi, deepest)
    }

    /// Sinkage of the truth model itself (no load fallback), m.
    fn sinkage(soil: &TrueSoil, wheel: &WheelGeometry, load_n: f64, slip: f64) -> Result<f64> {
        soil.model
            .wheel_state(wheel, load_n, slip)
            .map(|s| s.sinkage_m)
            .map_err(|e| SimError::WheelModel {
                class: soil.class.to_string(),
                message: e.to_string(),
            })
    }

    /// One line per testbed combination: the soil's sinkage beside the
    /// published range, and every violation.
    fn check(scenario: &Scenario) -> Result<(Vec<String>, Vec<String>)> {
        let tb = scenario
            .testbed
            .as_ref()
            .ok_or(SimError::Log("no testbed".into()))?;
        let wheel = WheelGeometry {
            radius_m: tb.wheel_diameter_m / 2.0,
            width_m: tb.wheel_width_m,
            grouser_count: 0,
            grouser_height_m: 0.0,
        };
        let (mut lines, mut bad) = (Vec::new(), Vec::new());
        for c in &tb.combos {
            let spec = scenario
                .class(c.class)
                .ok_or(SimError::Log(format!("no {}", c.class)))?;
            let soil = true_soil(spec, &[0.0; SCATTER_DIMS], wheel.width_m);
            let TruthWheelModel::Soil(contact) = soil.model else {
                continue;
            };
            let label = format!("{} {:.1} N", c.class, c.load_n);
            let (lo, hi, deepest) =
                published_static_range(family(c.class), &contact.bekker, &wheel, c.load_n);
            let z0 = match sinkage(&soil, &wheel, c.load_n, 0.0) {
                Ok(z) => z,
                Err(e) => {
                    bad.push(format!("{label}: static: {e}"));
                    continue;
                }
            };
            let mut line = format!(
                "{label}: static {:.1} mm (published {:.1}-{:.1} mm, deepest {deepest})",
                z0 * 1e3,
                lo * 1e3,
                hi * 1e3
            );
            if z0 < lo / EDGE || z0 > hi * EDGE {
                bad.push(format!(
                    "{label}: static sinkage {:.1} mm outside {:.1}-{:.1} mm",
                    z0 * 1e3,
                    lo * 1e3,
                    hi * 1e3
                ));
            }
            for slip in SLIPS {
                let zi = match sinkage(&soil, &wheel, c.load_n, slip) {
                    Ok(z) => z,
                    Err(e) => {
                        bad.push(format!("{label}: i = {slip}: {e}"));
                        continue;
                    }
                };
                let ratio = zi / z0;
                let max = hi * lyasko_ratio(slip);
                line.push_str(&format!(
                    "; i = {slip}: {:.1} mm (x{ratio:.2}, Lyasko x{:.2}, max {:.1} mm)",
                    zi * 1e3,
                    lyasko_ratio(slip),
                    max * 1e3
                ));
                if ratio < 1.0 || ratio > lyasko_ratio(slip) * EDGE {
                    bad.push(format!("{label}: slip-sinkage ratio {ratio:.2} at i = {slip} outside [1, {:.2}] (Lyasko 2010)", lyasko_ratio(slip)));
                }
                if zi > max * EDGE {
                    bad.push(format!(
                        "{label}: sinkage {:.1} mm at i = {slip} above {:.1} mm",
                        zi * 1e3,
                        max * 1e3
                    ));
                }
                let (l_lo, l_hi) = MEASURED_LOOSE_GRANULAR_LOAD_N;
                let granular =
                    matches!(c.class, TerrainClass::OrangeSand | TerrainClass::Bentonite);
                if granular && (l_lo..=l_hi).contains(&c.load_n) {
                    // Only the upper end: the measuring wheel (r = 58 mm) is
                    // smaller than the testbed's, so it sinks deeper.
                    let (_, m_hi) = MEASURED_LOOSE_GRANULAR_MM;
                    if zi * 1e3 > m_hi {
                        bad.push(format!(
                            "{label}: sinkage {:.1} mm at i = {slip} above the measured {m_hi} mm",
                            zi * 1e3
                        ));
                    }
                }
            }
            lines.push(line);
        }
        Ok((lines, bad))
    }

    #[test]
    fn testbed_soils_sink_within_published_ranges() -> Result<()> {
        let (lines, bad) = check(&Scenario::builtin("testbed")?)?;
        for l in &lines {
            println!("{l}");
        }
        assert!(lines.len() >= 12, "every testbed combination is checked");
        assert!(bad.is_empty(), "{}", bad.join("\n"));
        Ok(())
    }
}

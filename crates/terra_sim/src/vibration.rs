//! The contact microphone on the right-front strut (2.1.3; Fig. 2-5),
//! synthesized at 44.1 kHz from physical causes:
//!
//! * **motor and gearbox tones** that follow wheel speed: the right-front
//!   motor's shaft rate (wheel rate x 492), its commutation and first
//!   planetary-mesh harmonics, louder under load; the other three motors
//!   weaker, transmitted through the chassis;
//! * **grouser impacts** at the grouser-passing frequency (20 per wheel
//!   turn), sharp on rock, soft in sand, muffled in grass;
//! * **terrain broadband excitation**: rolling/scraping noise whose level
//!   and corner frequency depend on the class (rock: bright; sand: low
//!   broadband; grass: damped), plus random micro-impacts (rock
//!   asperities, shells in sand, snapping stems) and a jolt whenever a
//!   rigid contact breaks loose (stick-slip);
//! * **structural resonances** of strut and wheel (two-pole modes whose
//!   damping rises on soft terrain);
//! * **microphone noise** and mains hum of the laptop input.
//!
//! Class spectra overlap by construction: the named parameter
//! `sensors.vibration.class_overlap` blends each class's excitation
//! parameters toward the mean of the classes, and `excitation_scatter`
//! varies them log-normally per 20 cm patch.
//!
//! **Determinism:** excitation is generated in 1 s blocks in parallel, each
//! block from its own seeded stream; the filters then run serially.

use rayon::prelude::*;
use terra_core::{TerrainClass, grid::PatchIndex};

use crate::random::{mix64, normal, stream, uniform};
use crate::scenario::Scenario;

/// Excitation parameters of the microphone model while the RF wheel is on
/// one (patch, class): the class values after overlap blending and patch scatter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExcitationParams {
    /// Broadband level per (m/s) of contact speed (relative units).
    pub broadband_level: f32,
    /// Broadband corner frequency, Hz.
    pub broadband_corner_hz: f32,
    /// Micro-impacts per metre of rolling or sliding.
    pub impacts_per_m: f32,
    /// Micro-impact amplitude.
    pub impact_level: f32,
    /// Impact pulse duration, s.
    pub impact_duration_s: f32,
    /// Grouser impact amplitude.
    pub grouser_level: f32,
    /// Structural-mode damping multiplier.
    pub mode_damping: f32,
}

impl Default for ExcitationParams {
    fn default() -> Self {
        ExcitationParams {
            broadband_level: 1.0,
            broadband_corner_hz: 3000.0,
            impacts_per_m: 5.0,
            impact_level: 1.0,
            impact_duration_s: 0.0005,
            grouser_level: 1.0,
            mode_damping: 1.0,
        }
    }
}

/// Physical state of one 427.2 Hz physics step, as the microphone needs it (truth).
#[derive(Debug, Clone, Copy)]
pub(crate) struct StepRecord {
    pub rf_omega_rad_per_s: f32,
    pub other_omega_rad_per_s: f32,
    pub rf_torque_nm: f32,
    pub ground_speed_m_per_s: f32,
    pub slip_speed_m_per_s: f32,
    /// Cumulative number of grousers that have entered the terrain.
    pub grouser_count: f64,
    /// Whether a rigid contact is sliding (stick-slip).
    pub sliding: bool,
    pub excitation: ExcitationParams,
}

/// Structural modes `(frequency_hz, quality factor, gain)` of the strut and wheel.
const MODES: [(f64, f64, f64); 6] = [
    (190.0, 6.0, 0.5),
    (640.0, 9.0, 1.0),
    (1480.0, 12.0, 0.8),
    (3150.0, 14.0, 0.6),
    (5300.0, 10.0, 0.45),
    (8900.0, 8.0, 0.3),
];
/// Fraction of the excitation reaching the microphone directly (not through a mode).
const DIRECT_PATH: f64 = 0.25;
/// Nominal contact speed used to normalise excitation levels, m/s.
const NOMINAL_SPEED_M_PER_S: f64 = 0.03;
/// Overall scale from model units to ADC full scale (before `gain`).
const FULL_SCALE_PER_UNIT: f64 = 0.02;
/// Motor-shaft harmonics of the right-front motor: `(multiple, relative amplitude)`;
/// 6x = commutation of a 3-segment brush motor, 9.7x = first planetary mesh.
const RF_TONES: [(f64, f64); 5] = [(1.0, 0.5), (2.0, 0.3), (6.0, 1.0), (9.7, 0.6), (12.0, 0.35)];

/// The class excitation parameters after overlap blending, one per scenario class.
pub(crate) fn blended_class_params(scenario: &Scenario) -> Vec<(TerrainClass, ExcitationParams)> {
    let o = scenario.sensors.vibration.class_overlap;
    let n = scenario.classes.len().max(1) as f64;
    // Blend in the log domain for positive scale parameters.
    let mean_log = |f: &dyn Fn(&crate::scenario::VibrationClassSpec) -> f64| {
        scenario
            .classes
            .iter()
            .map(|c| f(&c.vibration).max(1e-9).ln())
            .sum::<f64>()
            / n
    };
    let blend = |own: f64, mean: f64| ((1.0 - o) * own.max(1e-9).ln() + o * mean).exp() as f32;
    let m_bb = mean_log(&|v| v.broadband_level);
    let m_corner = mean_log(&|v| v.broadband_corner_hz);
    let m_rate = mean_log(&|v| v.impacts_per_m + 0.1);
    let m_imp = mean_log(&|v| v.impact_level);
    let m_dur = mean_log(&|v| v.impact_duration_s);
    let m_grouser = mean_log(&|v| v.grouser_level);
    let m_damp = mean_log(&|v| v.mode_damping);
    scenario
        .classes
        .iter()
        .map(|c| {
            let v = &c.vibration;
            (
                c.name,
                ExcitationParams {
                    broadband_level: blend(v.broadband_level, m_bb),
                    broadband_corner_hz: blend(v.broadband_corner_hz, m_corner),
                    impacts_per_m: blend(v.impacts_per_m + 0.1, m_rate),
                    impact_level: blend(v.impact_level, m_imp),
                    impact_duration_s: blend(v.impact_duration_s, m_dur),
                    grouser_level: blend(v.grouser_level, m_grouser),
                    mode_damping: blend(v.mode_damping, m_damp),
                },
            )
        })
        .collect()
}

/// Per-patch log-normal scatter of the excitation (local compaction, moisture, shells).
pub(crate) fn scatter_excitation(
    base: ExcitationParams,
    cv: f64,
    seed: u64,
    patch: PatchIndex,
    class: TerrainClass,
) -> ExcitationParams {
    let key = mix64((patch.forward as u32 as u64) << 32 | patch.right as u32 as u64)
        ^ u64::from(class.code());
    let mut rng = stream(seed, "vibration.patch", key);
    let mut f = |x: f32, scale: f64| (f64::from(x) * (cv * scale * normal(&mut rng)).exp()) as f32;
    ExcitationParams {
        broadband_level: f(base.broadband_level, 1.0),
        broadband_corner_hz: f(base.broadband_corner_hz, 0.5),
        impacts_per_m: f(base.impacts_per_m, 1.0),
        impact_level: f(base.impact_level, 1.0),
        impact_duration_s: f(base.impact_duration_s, 0.4),
        grouser_level: f(base.grouser_level, 0.8),
        mode_damping: f(base.mode_damping, 0.3).max(0.1),
    }
}

/// One impulsive event.
#[derive(Debug, Clone, Copy)]
struct Impact {
    t_s: f64,
    amplitude: f64,
    duration_s: f64,
}

/// Synthesize the microphone signal for `steps` (physics step `dt_s`),
/// `n_samples` long at `sample_rate_hz`, as 16-bit PCM.
pub(crate) fn synthesize(
    scenario: &Scenario,
    seed: u64,
    steps: &[StepRecord],
    dt_s: f64,
    n_samples: usize,
    gear_ratio: f64,
) -> Vec<i16> {
    let vib = &scenario.sensors.vibration;
    let fs = f64::from(vib.sample_rate_hz);
    if steps.is_empty() || n_samples == 0 {
        return vec![0; n_samples];
    }
    let step_of = |n: usize| ((n as f64 / fs / dt_s) as usize).min(steps.len() - 1);

    // 1. Impulsive events, serially (few thousand).
    let mut erng = stream(seed, "vibration.events", 0);
    let mut events: Vec<Impact> = Vec::new();
    let mut prev_grousers = steps[0].grouser_count;
    let mut prev_sliding = false;
    for (k, s) in steps.iter().enumerate() {
        let e = &s.excitation;
        let t0 = k as f64 * dt_s;
        let travel = f64::from(s.ground_speed_m_per_s) + 0.5 * f64::from(s.slip_speed_m_per_s);
        let lambda = f64::from(e.impacts_per_m) * travel * dt_s;
        let u = uniform(&mut erng, 0.0, 1.0);
        if u < lambda {
            events.push(Impact {
                t_s: t0 + uniform(&mut erng, 0.0, dt_s),
                amplitude: f64::from(e.impact_level) * (0.6 * normal(&mut erng)).exp(),
                duration_s: f64::from(e.impact_duration_s) * uniform(&mut erng, 0.7, 1.4),
            });
        }
        let g = s.grouser_count;
        if g.floor() > prev_grousers.floor() {
            let frac = (g.floor() - prev_grousers) / (g - prev_grousers).max(1e-12);
            events.push(Impact {
                t_s: t0 - dt_s + frac.clamp(0.0, 1.0) * dt_s,
                amplitude: f64::from(e.grouser_level)
                    * (0.7 + 0.3 * f64::from(s.rf_torque_nm).abs())
                    * (0.3 * normal(&mut erng)).exp(),
                duration_s: 2.0 * f64::from(e.impact_duration_s),
            });
        }
        if s.sliding && !prev_sliding {
            events.push(Impact {
                t_s: t0,
                amplitude: 2.5 * f64::from(e.impact_level),
                duration_s: f64::from(e.impact_duration_s),
            });
        }
        prev_grousers = g;
        prev_sliding = s.sliding;
    }
    events.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));

    // 2. Excitation and direct signal in parallel 1 s blocks.
    let block = vib.sample_rate_hz as usize;
    let mut broadband = vec![0.0f32; n_samples];
    let mut impulses = vec![0.0f32; n_samples];
    let mut direct = vec![0.0f32; n_samples];
    // Motor phases at step starts (cycles), serially.
    let mut rf_phase = Vec::with_capacity(steps.len());
    let mut other_phase = Vec::with_capacity(steps.len());
    let (mut pr, mut po) = (0.0f64, 0.0f64);
    let to_hz = gear_ratio / std::f64::consts::TAU;
    for s in steps {
        rf_phase.push(pr);
        other_phase.push(po);
        pr = (pr + f64::from(s.rf_omega_rad_per_s) * to_hz * dt_s).fract();
        po = (po + f64::from(s.other_omega_rad_per_s) * to_hz * dt_s).fract();
    }
    let max_pulse_s = 0.05;
    broadband
        .par_chunks_mut(block)
        .zip(impulses.par_chunks_mut(block))
        .zip(direct.par_chunks_mut(block))
        .enumerate()
        .for_each(|(b, ((bb, imp), dir))| {
            let mut rng = stream(seed, "vibration.block", b as u64);
            let n0 = b * block;
            let mut current_step = usize::MAX;
            let mut tone = [(0.0f64, 0.0f64, 1.0f64, 0.0f64, 0.0f64); RF_TONES.len() + 2];
            let mut bb_scale = 0.0;
            for (i, ((x_bb, _), x_dir)) in bb
                .iter_mut()
                .zip(imp.iter())
                .zip(dir.iter_mut())
                .enumerate()
            {
                let n = n0 + i;
                let k = step_of(n);
                let s = &steps[k];
                if k != current_step {
                    current_step = k;
                    let t = n as f64 / fs;
                    let since = t - k as f64 * dt_s;
                    let load = 0.3 + f64::from(s.rf_torque_nm).abs();
                    let f_rf = f64::from(s.rf_omega_rad_per_s) * to_hz;
                    let f_o = f64::from(s.other_omega_rad_per_s) * to_hz;
                    let amp = vib.motor_tone;
                    for (j, (mult, rel)) in RF_TONES.iter().enumerate() {
                        let phase = std::f64::consts::TAU * mult * (rf_phase[k] + f_rf * since);
                        let w = std::f64::consts::TAU * mult * f_rf / fs;
                        let a = if f_rf > 0.1 { amp * rel * load } else { 0.0 };
                        tone[j] = (phase.sin(), phase.cos(), w.cos(), w.sin(), a);
                    }
                    for (j, mult) in [1.0f64, 6.0].iter().enumerate() {
                        let phase = std::f64::consts::TAU * mult * (other_phase[k] + f_o * since);
                        let w = std::f64::consts::TAU * mult * f_o / fs;
                        let a = if f_o > 0.1 { amp * 0.25 } else { 0.0 };
                        tone[RF_TONES.len() + j] = (phase.sin(), phase.cos(), w.cos(), w.sin(), a);
                    }
                    let speed = f64::from(s.ground_speed_m_per_s) + f64::from(s.slip_speed_m_per_s);
                    bb_scale = f64::from(s.excitation.broadband_level)
                        * (speed / NOMINAL_SPEED_M_PER_S).sqrt();
                }
                *x_bb = (bb_scale * normal(&mut rng)) as f32;
                let mut d = 0.0;
                for tn in &mut tone {
                    d += tn.4 * tn.0;
                    let (sn, cs) = (tn.0 * tn.2 + tn.1 * tn.3, tn.1 * tn.2 - tn.0 * tn.3);
                    tn.0 = sn;
                    tn.1 = cs;
                }
                let t = n as f64 / fs;
                d += vib.hum
                    * ((std::f64::consts::TAU * 60.0 * t).sin()
                        + 0.3 * (std::f64::consts::TAU * 180.0 * t).sin());
                d += vib.mic_noise * normal(&mut rng);
                *x_dir = d as f32;
            }
            // Impulses overlapping this block.
            let t_lo = n0 as f64 / fs;
            let t_hi = (n0 + imp.len()) as f64 / fs;
            let first = events.partition_point(|e| e.t_s < t_lo - max_pulse_s);
            for e in events[first..].iter().take_while(|e| e.t_s < t_hi) {
                let a = ((e.t_s * fs).ceil() as usize).max(n0);
                let end = (((e.t_s + e.duration_s) * fs).ceil() as usize).min(n0 + imp.len());
                for n in a..end {
                    let tau = (n as f64 / fs - e.t_s) / e.duration_s;
                    imp[n - n0] += (e.amplitude * (std::f64::consts::PI * tau).sin()) as f32;
                }
            }
        });

    // 3. Serial filters: broadband low-pass, structural modes.
    let mut mrng = stream(seed, "vibration.modes", 0);
    let modes: Vec<(f64, f64, f64)> = MODES
        .iter()
        .map(|&(f, q, g)| (f * (1.0 + vib.mode_scatter * normal(&mut mrng)), q, g))
        .collect();
    let mut lp = 0.0f64;
    let mut state = vec![[0.0f64; 2]; modes.len()];
    let mut coeffs = vec![(0.0f64, 0.0f64, 0.0f64); modes.len()];
    let mut current_step = usize::MAX;
    let mut lp_a = 0.0;
    let scale = FULL_SCALE_PER_UNIT * vib.gain;
    let mut out = vec![0i16; n_samples];
    for n in 0..n_samples {
        let k = step_of(n);
        if k != current_step {
            current_step = k;
            let e = &steps[k].excitation;
            lp_a = 1.0 - (-std::f64::consts::TAU * f64::from(e.broadband_corner_hz) / fs).exp();
            for (c, &(f, q, g)) in coeffs.iter_mut().zip(&modes) {
                let q_eff = q / f64::from(e.mode_damping);
                let rad = (-std::f64::consts::PI * f / (q_eff * fs)).exp();
                let w = std::f64::consts::TAU * f / fs;
                *c = (2.0 * rad * w.cos(), rad * rad, g * (1.0 - rad) * 4.0);
            }
        }
        lp += lp_a * (f64::from(broadband[n]) - lp);
        let x = lp + f64::from(impulses[n]);
        let mut y = DIRECT_PATH * x;
        for (st, c) in state.iter_mut().zip(&coeffs) {
            let v = c.0 * st[0] - c.1 * st[1] + c.2 * x;
            st[1] = st[0];
            st[0] = v;
            y += v;
        }
        // The direct signal (tones, hum, mic noise) is already in full-scale units.
        let value = y * scale + f64::from(direct[n]);
        out[n] = (value * f64::from(i16::MAX))
            .round()
            .clamp(f64::from(i16::MIN), f64::from(i16::MAX)) as i16;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_overlap_makes_class_excitation_identical() -> crate::Result<()> {
        let mut s = Scenario::builtin("beach")?;
        s.sensors.vibration.class_overlap = 1.0;
        let p = blended_class_params(&s);
        for w in p.windows(2) {
            let (a, b) = (w[0].1, w[1].1);
            assert!((a.broadband_level - b.broadband_level).abs() < 1e-5);
            assert!((a.broadband_corner_hz - b.broadband_corner_hz).abs() < 1e-2);
        }
        s.sensors.vibration.class_overlap = 0.0;
        let p = blended_class_params(&s);
        let rock = p
            .iter()
            .find(|(c, _)| *c == TerrainClass::Rock)
            .map(|x| x.1)
            .unwrap_or_default();
        let grass = p
            .iter()
            .find(|(c, _)| *c == TerrainClass::BeachGrass)
            .map(|x| x.1)
            .unwrap_or_default();
        assert!(
            rock.broadband_corner_hz > grass.broadband_corner_hz
                && rock.impact_duration_s < grass.impact_duration_s
        );
        Ok(())
    }

    /// Fraction of signal power above roughly 4 kHz (first-difference energy
    /// ratio), and the RMS, of two seconds rolling on one class.
    fn brightness(scenario: &Scenario, class: TerrainClass) -> (f64, f64) {
        let p = blended_class_params(scenario)
            .into_iter()
            .find(|(c, _)| *c == class)
            .map(|x| x.1)
            .unwrap_or_default();
        let dt = 1.0 / 427.2;
        let steps: Vec<StepRecord> = (0..855)
            .map(|k| StepRecord {
                rf_omega_rad_per_s: 0.3,
                other_omega_rad_per_s: 0.3,
                rf_torque_nm: 0.5,
                ground_speed_m_per_s: 0.03,
                slip_speed_m_per_s: 0.0,
                grouser_count: k as f64 * dt * 0.3 / std::f64::consts::TAU * 20.0,
                sliding: false,
                excitation: p,
            })
            .collect();
        let x = synthesize(scenario, 9, &steps, dt, 88_200, 492.0);
        let x: Vec<f64> = x.iter().map(|&v| f64::from(v)).collect();
        let power: f64 = x.iter().map(|v| v * v).sum();
        let diff: f64 = x.windows(2).map(|w| (w[1] - w[0]).powi(2)).sum();
        (diff / power.max(1.0), (power / x.len() as f64).sqrt())
    }

    #[test]
    fn rock_rings_brighter_than_sand_and_grass_is_damped() -> crate::Result<()> {
        let s = Scenario::builtin("beach")?;
        let (rock, rock_rms) = brightness(&s, TerrainClass::Rock);
        let (sand, _) = brightness(&s, TerrainClass::Sand);
        let (grass, grass_rms) = brightness(&s, TerrainClass::BeachGrass);
        assert!(
            rock > sand && sand > grass,
            "HF ratios rock {rock} sand {sand} grass {grass}"
        );
        assert!(rock_rms > grass_rms, "rock {rock_rms} grass {grass_rms}");
        Ok(())
    }
}

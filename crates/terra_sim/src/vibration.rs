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

impl From<&crate::scenario::VibrationClassSpec> for ExcitationParams {
    /// A class's own values, before blending and scatter.
    fn from(v: &crate::scenario::VibrationClassSpec) -> Self {
        ExcitationParams {
            broadband_level: v.broadband_level as f32,
            broadband_corner_hz: v.broadband_corner_hz as f32,
            impacts_per_m: v.impacts_per_m as f32,
            impact_level: v.impact_level as f32,
            impact_duration_s: v.impact_duration_s as f32,
            grouser_level: v.grouser_level as f32,
            mode_damping: v.mode_damping as f32,
        }
    }
}

impl Default for ExcitationParams {
    /// The scenario's default class ([`crate::scenario::VibrationClassSpec`]).
    fn default() -> Self {
        Self::from(&crate::scenario::VibrationClassSpec::default())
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

/// Physics steps held back from synthesis, so the traverse may still trim
/// the steps past its last 26.7 Hz sample (at most `STEPS_PER_SAMPLE`).
const HOLD_STEPS: usize = 4 * crate::traverse::STEPS_PER_SAMPLE;
/// Longest impulse the block synthesis looks back for, s.
const MAX_PULSE_S: f64 = 0.05;
/// 1 s blocks synthesized together (in parallel) before the serial filters.
const BLOCKS_PER_BATCH: usize = 8;

/// One committed physics step: its record and the motor phases at its start.
struct Committed {
    step: StepRecord,
    rf_phase: f64,
    other_phase: f64,
}

/// The microphone synthesizer, fed physics steps as the traverse produces
/// them and emitting 16-bit PCM in 1 s blocks, so neither the steps nor the
/// signal of a traverse are ever held whole: memory is a few seconds of
/// each, whatever the length. The output equals synthesizing the whole
/// traverse at once, sample for sample (a unit test checks this for
/// arbitrary feeding patterns).
///
/// Order of work per batch of [`BLOCKS_PER_BATCH`] blocks: impulsive events
/// (serial, in step order, from one seeded stream), excitation and direct
/// signal per 1 s block (in parallel, each block its own seeded stream),
/// then the low-pass and structural-mode filters (serial, state carried).
pub(crate) struct VibrationSynth {
    seed: u64,
    fs: f64,
    dt_s: f64,
    to_hz: f64,
    block: usize,
    motor_tone: f64,
    hum: f64,
    mic_noise: f64,
    scale: f64,
    /// Steps pushed but not yet committed (may still be trimmed).
    pending: std::collections::VecDeque<StepRecord>,
    /// Committed steps from global index `base` on.
    committed: std::collections::VecDeque<Committed>,
    base: usize,
    n_committed: usize,
    /// Motor phases at the start of the next step to commit, cycles.
    phase: (f64, f64),
    // Event generation state (serial over committed steps).
    erng: crate::random::SimRng,
    prev_grousers: Option<f64>,
    prev_sliding: bool,
    /// Events not yet behind the synthesis front, sorted by time.
    events: Vec<Impact>,
    // Filter state (serial over samples).
    modes: Vec<(f64, f64, f64)>,
    lp: f64,
    lp_a: f64,
    state: Vec<[f64; 2]>,
    coeffs: Vec<(f64, f64, f64)>,
    filter_step: usize,
    /// Next block to synthesize.
    next_block: usize,
    /// Blocks per batch ([`BLOCKS_PER_BATCH`]; tests vary it).
    batch_blocks: usize,
}

impl VibrationSynth {
    /// A synthesizer for physics steps of `dt_s` and a drivetrain of
    /// `gear_ratio` (motor turns per wheel turn).
    pub(crate) fn new(scenario: &Scenario, seed: u64, dt_s: f64, gear_ratio: f64) -> Self {
        let vib = &scenario.sensors.vibration;
        let mut mrng = stream(seed, "vibration.modes", 0);
        let modes: Vec<(f64, f64, f64)> = MODES
            .iter()
            .map(|&(f, q, g)| (f * (1.0 + vib.mode_scatter * normal(&mut mrng)), q, g))
            .collect();
        VibrationSynth {
            seed,
            fs: f64::from(vib.sample_rate_hz),
            dt_s,
            to_hz: gear_ratio / std::f64::consts::TAU,
            block: (vib.sample_rate_hz as usize).max(1),
            motor_tone: vib.motor_tone,
            hum: vib.hum,
            mic_noise: vib.mic_noise,
            scale: FULL_SCALE_PER_UNIT * vib.gain,
            pending: std::collections::VecDeque::new(),
            committed: std::collections::VecDeque::new(),
            base: 0,
            n_committed: 0,
            phase: (0.0, 0.0),
            erng: stream(seed, "vibration.events", 0),
            prev_grousers: None,
            prev_sliding: false,
            events: Vec::new(),
            state: vec![[0.0f64; 2]; modes.len()],
            coeffs: vec![(0.0f64, 0.0f64, 0.0f64); modes.len()],
            modes,
            lp: 0.0,
            lp_a: 0.0,
            filter_step: usize::MAX,
            next_block: 0,
            batch_blocks: BLOCKS_PER_BATCH,
        }
    }

    /// Feed the next physics step; `sink` receives every block that is now
    /// complete.
    pub(crate) fn push<E>(
        &mut self,
        step: StepRecord,
        sink: &mut dyn FnMut(&[i16]) -> Result<(), E>,
    ) -> Result<(), E> {
        self.pending.push_back(step);
        if self.pending.len() <= HOLD_STEPS {
            return Ok(());
        }
        if let Some(s) = self.pending.pop_front() {
            self.commit(s);
        }
        // A batch of blocks is ready once every step its samples use, and
        // every step whose events can reach into it, is committed.
        let batch = self.block * self.batch_blocks;
        let end_n = (self.next_block * self.block + batch) as f64;
        let needed = (end_n / self.fs / self.dt_s) as usize + 3;
        if self.n_committed > needed {
            self.synthesize_batch(self.batch_blocks, usize::MAX, sink)?;
        }
        Ok(())
    }

    /// Keep only the first `n_steps` steps (the traverse trims steps past
    /// its last sample), then emit the rest of the signal up to `n_samples`
    /// samples in total.
    pub(crate) fn finish<E>(
        mut self,
        n_steps: usize,
        n_samples: usize,
        sink: &mut dyn FnMut(&[i16]) -> Result<(), E>,
    ) -> Result<(), E> {
        let keep = n_steps.saturating_sub(self.n_committed);
        self.pending.truncate(keep);
        while let Some(s) = self.pending.pop_front() {
            self.commit(s);
        }
        // The hold-back margin exceeds any trim, so nothing emitted is trimmed.
        debug_assert!(self.n_committed == n_steps.max(self.n_committed.min(n_steps)));
        if self.n_committed == 0 {
            // No steps: silence.
            let zeros = vec![0i16; self.block];
            let mut left = n_samples;
            while left > 0 {
                let n = left.min(self.block);
                sink(&zeros[..n])?;
                left -= n;
            }
            return Ok(());
        }
        while self.next_block * self.block < n_samples {
            let left = n_samples - self.next_block * self.block;
            let blocks = left.div_ceil(self.block).min(self.batch_blocks);
            self.synthesize_batch(blocks, n_samples, sink)?;
        }
        Ok(())
    }

    /// Commit step `n_committed`: its phases and its impulsive events.
    fn commit(&mut self, s: StepRecord) {
        let k = self.n_committed;
        let dt_s = self.dt_s;
        let prev_grousers = *self.prev_grousers.get_or_insert(s.grouser_count);
        let e = &s.excitation;
        let t0 = k as f64 * dt_s;
        let travel = f64::from(s.ground_speed_m_per_s) + 0.5 * f64::from(s.slip_speed_m_per_s);
        let lambda = f64::from(e.impacts_per_m) * travel * dt_s;
        let erng = &mut self.erng;
        let mut fresh: Vec<Impact> = Vec::new();
        if uniform(erng, 0.0, 1.0) < lambda {
            fresh.push(Impact {
                t_s: t0 + uniform(erng, 0.0, dt_s),
                amplitude: f64::from(e.impact_level) * (0.6 * normal(erng)).exp(),
                duration_s: f64::from(e.impact_duration_s) * uniform(erng, 0.7, 1.4),
            });
        }
        let g = s.grouser_count;
        if g.floor() > prev_grousers.floor() {
            let frac = (g.floor() - prev_grousers) / (g - prev_grousers).max(1e-12);
            fresh.push(Impact {
                t_s: t0 - dt_s + frac.clamp(0.0, 1.0) * dt_s,
                amplitude: f64::from(e.grouser_level)
                    * (0.7 + 0.3 * f64::from(s.rf_torque_nm).abs())
                    * (0.3 * normal(erng)).exp(),
                duration_s: 2.0 * f64::from(e.impact_duration_s),
            });
        }
        if s.sliding && !self.prev_sliding {
            fresh.push(Impact {
                t_s: t0,
                amplitude: 2.5 * f64::from(e.impact_level),
                duration_s: f64::from(e.impact_duration_s),
            });
        }
        self.prev_grousers = Some(g);
        self.prev_sliding = s.sliding;
        if !fresh.is_empty() {
            // Stable: equal times keep generation order, as one global sort would.
            self.events.extend(fresh);
            self.events.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
        }
        let (pr, po) = self.phase;
        self.phase = (
            (pr + f64::from(s.rf_omega_rad_per_s) * self.to_hz * dt_s).fract(),
            (po + f64::from(s.other_omega_rad_per_s) * self.to_hz * dt_s).fract(),
        );
        self.committed.push_back(Committed {
            step: s,
            rf_phase: pr,
            other_phase: po,
        });
        self.n_committed += 1;
    }

    /// Synthesize `blocks` blocks from `next_block` on (the last cut at
    /// `n_samples`), filter them and hand them to `sink`; then drop the
    /// steps and events behind the new front.
    fn synthesize_batch<E>(
        &mut self,
        blocks: usize,
        n_samples: usize,
        sink: &mut dyn FnMut(&[i16]) -> Result<(), E>,
    ) -> Result<(), E> {
        let (fs, dt_s, block) = (self.fs, self.dt_s, self.block);
        let n0_batch = self.next_block * block;
        let len = (blocks * block).min(n_samples.saturating_sub(n0_batch));
        if len == 0 {
            return Ok(());
        }
        let last_step = self.n_committed - 1;
        let base = self.base;
        let step_of = |n: usize| ((n as f64 / fs / dt_s) as usize).min(last_step);
        let committed = &self.committed;
        let at = |k: usize| &committed[k - base];
        let events = &self.events;
        let first_block = self.next_block;
        let (motor_tone, hum, mic_noise, seed, to_hz) = (
            self.motor_tone,
            self.hum,
            self.mic_noise,
            self.seed,
            self.to_hz,
        );

        let mut broadband = vec![0.0f32; len];
        let mut impulses = vec![0.0f32; len];
        let mut direct = vec![0.0f32; len];
        broadband
            .par_chunks_mut(block)
            .zip(impulses.par_chunks_mut(block))
            .zip(direct.par_chunks_mut(block))
            .enumerate()
            .for_each(|(j, ((bb, imp), dir))| {
                let b = first_block + j;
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
                    if k != current_step {
                        current_step = k;
                        let c = at(k);
                        let s = &c.step;
                        let t = n as f64 / fs;
                        let since = t - k as f64 * dt_s;
                        let load = 0.3 + f64::from(s.rf_torque_nm).abs();
                        let f_rf = f64::from(s.rf_omega_rad_per_s) * to_hz;
                        let f_o = f64::from(s.other_omega_rad_per_s) * to_hz;
                        for (j, (mult, rel)) in RF_TONES.iter().enumerate() {
                            let phase = std::f64::consts::TAU * mult * (c.rf_phase + f_rf * since);
                            let w = std::f64::consts::TAU * mult * f_rf / fs;
                            let a = if f_rf > 0.1 {
                                motor_tone * rel * load
                            } else {
                                0.0
                            };
                            tone[j] = (phase.sin(), phase.cos(), w.cos(), w.sin(), a);
                        }
                        for (j, mult) in [1.0f64, 6.0].iter().enumerate() {
                            let phase =
                                std::f64::consts::TAU * mult * (c.other_phase + f_o * since);
                            let w = std::f64::consts::TAU * mult * f_o / fs;
                            let a = if f_o > 0.1 { motor_tone * 0.25 } else { 0.0 };
                            tone[RF_TONES.len() + j] =
                                (phase.sin(), phase.cos(), w.cos(), w.sin(), a);
                        }
                        let speed =
                            f64::from(s.ground_speed_m_per_s) + f64::from(s.slip_speed_m_per_s);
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
                    d += hum
                        * ((std::f64::consts::TAU * 60.0 * t).sin()
                            + 0.3 * (std::f64::consts::TAU * 180.0 * t).sin());
                    d += mic_noise * normal(&mut rng);
                    *x_dir = d as f32;
                }
                // Impulses overlapping this block.
                let t_lo = n0 as f64 / fs;
                let t_hi = (n0 + imp.len()) as f64 / fs;
                let first = events.partition_point(|e| e.t_s < t_lo - MAX_PULSE_S);
                for e in events[first..].iter().take_while(|e| e.t_s < t_hi) {
                    let a = ((e.t_s * fs).ceil() as usize).max(n0);
                    let end = (((e.t_s + e.duration_s) * fs).ceil() as usize).min(n0 + imp.len());
                    for n in a..end {
                        let tau = (n as f64 / fs - e.t_s) / e.duration_s;
                        imp[n - n0] += (e.amplitude * (std::f64::consts::PI * tau).sin()) as f32;
                    }
                }
            });

        // Serial filters: broadband low-pass, structural modes.
        let mut out = vec![0i16; len];
        for (i, o) in out.iter_mut().enumerate() {
            let n = n0_batch + i;
            let k = step_of(n);
            if k != self.filter_step {
                self.filter_step = k;
                let e = &at(k).step.excitation;
                self.lp_a =
                    1.0 - (-std::f64::consts::TAU * f64::from(e.broadband_corner_hz) / fs).exp();
                for (c, &(f, q, g)) in self.coeffs.iter_mut().zip(&self.modes) {
                    let q_eff = q / f64::from(e.mode_damping);
                    let rad = (-std::f64::consts::PI * f / (q_eff * fs)).exp();
                    let w = std::f64::consts::TAU * f / fs;
                    *c = (2.0 * rad * w.cos(), rad * rad, g * (1.0 - rad) * 4.0);
                }
            }
            self.lp += self.lp_a * (f64::from(broadband[i]) - self.lp);
            let x = self.lp + f64::from(impulses[i]);
            let mut y = DIRECT_PATH * x;
            for (st, c) in self.state.iter_mut().zip(&self.coeffs) {
                let v = c.0 * st[0] - c.1 * st[1] + c.2 * x;
                st[1] = st[0];
                st[0] = v;
                y += v;
            }
            // The direct signal (tones, hum, mic noise) is already in full-scale units.
            let value = y * self.scale + f64::from(direct[i]);
            *o = (value * f64::from(i16::MAX))
                .round()
                .clamp(f64::from(i16::MIN), f64::from(i16::MAX)) as i16;
        }
        self.next_block += len.div_ceil(block);
        // Drop what the next batch no longer needs.
        let front_n = self.next_block * block;
        let front_step = step_of(front_n).saturating_sub(1);
        while self.base < front_step && self.committed.len() > 1 {
            self.committed.pop_front();
            self.base += 1;
        }
        let t_front = front_n as f64 / fs - MAX_PULSE_S;
        let behind = self.events.partition_point(|e| e.t_s < t_front);
        self.events.drain(..behind);
        sink(&out)
    }
}

/// Synthesize the microphone signal for `steps` (physics step `dt_s`),
/// `n_samples` long at `sample_rate_hz`, as 16-bit PCM, in memory (tests;
/// the traverse streams through [`VibrationSynth`]).
#[cfg(test)]
pub(crate) fn synthesize(
    scenario: &Scenario,
    seed: u64,
    steps: &[StepRecord],
    dt_s: f64,
    n_samples: usize,
    gear_ratio: f64,
) -> Vec<i16> {
    let mut out = Vec::with_capacity(n_samples);
    let mut synth = VibrationSynth::new(scenario, seed, dt_s, gear_ratio);
    let mut sink = |x: &[i16]| {
        out.extend_from_slice(x);
        Ok::<(), ()>(())
    };
    let fed: Result<(), ()> = steps
        .iter()
        .try_for_each(|s| synth.push(*s, &mut sink))
        .and_then(|()| synth.finish(steps.len(), n_samples, &mut sink));
    debug_assert!(fed.is_ok());
    out.truncate(n_samples);
    out
}

/// [`synthesize`] with batches of `batch_blocks` 1 s blocks.
#[cfg(test)]
fn synthesize_batched(
    scenario: &Scenario,
    steps: &[StepRecord],
    dt_s: f64,
    n_samples: usize,
    batch_blocks: usize,
) -> Vec<i16> {
    let mut out = Vec::new();
    let mut synth = VibrationSynth::new(scenario, 9, dt_s, 492.0);
    synth.batch_blocks = batch_blocks;
    let mut sink = |x: &[i16]| {
        out.extend_from_slice(x);
        Ok::<(), ()>(())
    };
    for s in steps {
        let _ = synth.push(*s, &mut sink);
    }
    let _ = synth.finish(steps.len(), n_samples, &mut sink);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_excitation_is_the_default_class_in_single_precision() {
        let p = ExcitationParams::default();
        assert_eq!(
            [
                p.broadband_level,
                p.broadband_corner_hz,
                p.impacts_per_m,
                p.impact_duration_s
            ],
            [1.0f32, 3000.0, 5.0, 0.0005]
        );
        assert_eq!(
            (p.impact_level, p.grouser_level, p.mode_damping),
            (1.0, 1.0, 1.0)
        );
    }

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

    /// Steps rolling over rock with speed changes and a stick-slip episode.
    fn varied_steps(scenario: &Scenario, n: usize, dt: f64) -> Vec<StepRecord> {
        let p = blended_class_params(scenario)
            .into_iter()
            .find(|(c, _)| *c == TerrainClass::Rock)
            .map(|x| x.1)
            .unwrap_or_default();
        let mut grousers = 0.0;
        (0..n)
            .map(|k| {
                let omega = 0.3 + 0.2 * (k as f64 * dt * 0.7).sin();
                grousers += omega * dt / std::f64::consts::TAU * 20.0;
                StepRecord {
                    rf_omega_rad_per_s: omega as f32,
                    other_omega_rad_per_s: 0.3,
                    rf_torque_nm: 0.5,
                    ground_speed_m_per_s: 0.03,
                    slip_speed_m_per_s: if k % 700 < 50 { 0.02 } else { 0.0 },
                    grouser_count: grousers,
                    sliding: k % 700 < 50,
                    excitation: p,
                }
            })
            .collect()
    }

    #[test]
    fn batching_does_not_change_a_sample() -> crate::Result<()> {
        let s = Scenario::builtin("beach")?;
        let dt = 1.0 / 427.2;
        // 5.3 s of steps, a trailing partial block, trimmed steps at the end.
        let steps = varied_steps(&s, 2265, dt);
        let n_samples = (2250.0 * dt * 44_100.0) as usize;
        let one = synthesize_batched(&s, &steps[..2250], dt, n_samples, 1);
        assert_eq!(one.len(), n_samples);
        assert!(one.iter().any(|&x| x != 0));
        for batch in [2, 3, 8] {
            assert_eq!(
                synthesize_batched(&s, &steps[..2250], dt, n_samples, batch),
                one,
                "batches of {batch} blocks"
            );
        }
        // Steps pushed past the kept count are dropped, as if never made.
        let mut trimmed = Vec::new();
        let mut synth = VibrationSynth::new(&s, 9, dt, 492.0);
        let mut sink = |x: &[i16]| {
            trimmed.extend_from_slice(x);
            Ok::<(), ()>(())
        };
        for st in &steps {
            let _ = synth.push(*st, &mut sink);
        }
        let _ = synth.finish(2250, n_samples, &mut sink);
        assert_eq!(trimmed, one);
        Ok(())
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

//! Seeded fault injection for `terralearn run` (issue 16, docs/faults.md):
//! the sensor side of a run made worse on purpose, to see the learner keep
//! going and measure how the map degrades.
//!
//! A [`FaultSpec`] names a **share** in `[0, 1]` for each kind of fault
//! and a `seed`; [`inject`] applies it to the [`SensorLog`] the learner
//! reads and returns a [`FaultPlan`] for the frames, which [`FaultyFrames`]
//! applies as the learner fetches them. The truth the evaluation reads is
//! never touched. Kinds ([`FAULT_KINDS`]), each with its own random stream
//! (changing one share leaves the others' faults where they were):
//!
//! | kind | unit the share is taken over | what happens |
//! |---|---|---|
//! | `stereo_drop` | stereo frames | the frame's pixels never arrive (a dropped frame) |
//! | `blank_range` | stereo frames not dropped | every range pixel NaN (stereo matched nothing) |
//! | `torque_gap` | `torque_gap_s` windows of the traverse | every torque sample in the window removed |
//! | `odometry_jump` | `jump_window_s` windows (not the first) | the pose estimate jumps at the window start by up to `max_jump_m` and `max_jump_rad`, and stays jumped (a rigid offset of everything after it) |
//! | `duplicate_timestamp` | samples of odometry, torque, belly sinkage and stereo frames | the sample is stamped with its predecessor's time (never two in a row) |
//! | `out_of_order` | the same samples | a sample arrives late: moved behind the samples of the next `max_delay_s` (up to); a stereo frame, whose index names its pixels, is instead stamped up to `max_delay_s` before the frame before it |
//!
//! Each unit draws one uniform number per kind and is faulty when it is
//! below the share, so a run at 20 % has every fault of the run at 10 %
//! with the same seed, and more. Same spec and log ⇒ same faults, byte for
//! byte.
//!
//! What the learner does about them is its own business
//! (`terra_system::learner::LearnerReport`, `terra_system::repair`): a
//! dropped frame or blank range is skipped with the reason, a torque gap
//! leaves slip cycles without a measurement, a jump is detected and
//! labels across it are skipped, duplicated and late samples go through
//! the reorder window. [`FaultOutcome`] puts the injected counts beside
//! what the learner reported.

use std::collections::BTreeMap;
use std::path::Path;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use terra_core::Timestamp;
use terra_log::{SensorLog, StereoFrame};
use terra_system::events::{FrameFetchError, FrameFetchErrorKind, FrameSource};
use terra_system::learner::LearnerReport;

use crate::error::{Result, RunError};

/// The fault kinds, as named in a [`FaultSpec`], TOML files and `--fault KIND=SHARE`.
pub const FAULT_KINDS: [&str; 6] = [
    "stereo_drop",
    "blank_range",
    "torque_gap",
    "odometry_jump",
    "duplicate_timestamp",
    "out_of_order",
];

/// How much of each fault to inject (docs/faults.md). All shares are in
/// `[0, 1]`; the other fields shape the faults. A TOML file holds the same
/// keys (any left out take their default; unknown keys are refused).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FaultSpec {
    /// Seed of every fault draw.
    pub seed: u64,
    /// Share of stereo frames dropped.
    pub stereo_drop: f64,
    /// Share of (delivered) stereo frames with all range NaN.
    pub blank_range: f64,
    /// Share of `torque_gap_s` windows without torque.
    pub torque_gap: f64,
    /// Share of `jump_window_s` windows that start with an odometry jump.
    pub odometry_jump: f64,
    /// Share of samples stamped with their predecessor's time.
    pub duplicate_timestamp: f64,
    /// Share of samples delivered out of order.
    pub out_of_order: f64,
    /// Length of a torque gap window, s.
    pub torque_gap_s: f64,
    /// Length of an odometry jump window, s.
    pub jump_window_s: f64,
    /// Largest jump of the position estimate, m (a jump is between a
    /// fifth of it and all of it, in a random direction).
    pub max_jump_m: f64,
    /// Largest jump of the heading estimate, rad (uniform in ±).
    pub max_jump_rad: f64,
    /// Longest delay of an out-of-order sample, s (uniform up to it). The
    /// learner's reorder window is 1 s, so with the default 1.5 s about a
    /// third of late samples are dropped and the rest put back.
    pub max_delay_s: f64,
}

impl Default for FaultSpec {
    fn default() -> Self {
        FaultSpec {
            seed: 0,
            stereo_drop: 0.0,
            blank_range: 0.0,
            torque_gap: 0.0,
            odometry_jump: 0.0,
            duplicate_timestamp: 0.0,
            out_of_order: 0.0,
            torque_gap_s: 2.0,
            jump_window_s: 10.0,
            max_jump_m: 0.3,
            max_jump_rad: 0.1,
            max_delay_s: 1.5,
        }
    }
}

impl FaultSpec {
    /// Every kind at `share`, the shapes at their defaults.
    pub fn uniform(share: f64, seed: u64) -> Self {
        let mut s = FaultSpec {
            seed,
            ..FaultSpec::default()
        };
        for k in FAULT_KINDS {
            // Every name of FAULT_KINDS is a share field.
            if let Some(v) = s.share_mut(k) {
                *v = share;
            }
        }
        s
    }

    fn share_mut(&mut self, kind: &str) -> Option<&mut f64> {
        Some(match kind {
            "stereo_drop" => &mut self.stereo_drop,
            "blank_range" => &mut self.blank_range,
            "torque_gap" => &mut self.torque_gap,
            "odometry_jump" => &mut self.odometry_jump,
            "duplicate_timestamp" => &mut self.duplicate_timestamp,
            "out_of_order" => &mut self.out_of_order,
            _ => return None,
        })
    }

    /// The share of `kind` ([`FAULT_KINDS`]).
    pub fn share(&self, kind: &str) -> Option<f64> {
        self.clone().share_mut(kind).map(|v| *v)
    }

    /// Set the share of `kind`.
    ///
    /// # Errors
    /// [`RunError::Config`] for a kind not in [`FAULT_KINDS`].
    pub fn set_share(&mut self, kind: &str, share: f64) -> Result<()> {
        match self.share_mut(kind) {
            Some(v) => {
                *v = share;
                Ok(())
            }
            None => Err(RunError::Config(format!(
                "unknown fault kind {kind:?}; the kinds are {}",
                FAULT_KINDS.join(", ")
            ))),
        }
    }

    /// Apply `KIND=SHARE` (the `--fault` flag).
    ///
    /// # Errors
    /// [`RunError::Config`] naming the argument.
    pub fn apply_assignment(&mut self, arg: &str) -> Result<()> {
        let (kind, value) = arg.split_once('=').ok_or_else(|| {
            RunError::Config(format!(
                "--fault {arg:?}: expected KIND=SHARE, e.g. stereo_drop=0.2 (kinds: {})",
                FAULT_KINDS.join(", ")
            ))
        })?;
        let share: f64 = value
            .trim()
            .parse()
            .map_err(|_| RunError::Config(format!("--fault {arg:?}: {value:?} is not a number")))?;
        self.set_share(kind.trim(), share)
            .map_err(|e| RunError::Config(format!("--fault {arg:?}: {e}")))
    }

    /// Read a spec from a TOML file.
    ///
    /// # Errors
    /// [`RunError::Config`] naming the file: unreadable, not TOML, an
    /// unknown key, or a value [`FaultSpec::validate`] refuses.
    pub fn from_toml_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| RunError::Config(format!("fault file {}: {e}", path.display())))?;
        let spec: FaultSpec = toml::from_str(&text)
            .map_err(|e| RunError::Config(format!("fault file {}: {e}", path.display())))?;
        spec.validate(&format!("fault file {}", path.display()))?;
        Ok(spec)
    }

    /// `--faults ARG`: a share for every kind (`0.2`, or `20%`) or a TOML
    /// file; `seed` is used unless the file sets its own.
    ///
    /// # Errors
    /// [`RunError::Config`] naming the argument or the file.
    pub fn from_arg(arg: &str, seed: u64) -> Result<Self> {
        let t = arg.trim();
        let number = t.strip_suffix('%').map_or_else(
            || t.parse::<f64>(),
            |p| p.trim().parse::<f64>().map(|v| v / 100.0),
        );
        let spec = match number {
            Ok(share) => FaultSpec::uniform(share, seed),
            Err(_) => {
                let path = Path::new(t);
                if !path.is_file() {
                    return Err(RunError::Config(format!(
                        "--faults {arg:?}: neither a share (0.2, 20%) nor a TOML file"
                    )));
                }
                let text = std::fs::read_to_string(path)
                    .map_err(|e| RunError::Config(format!("fault file {}: {e}", path.display())))?;
                let has_seed = toml::from_str::<toml::Table>(&text)
                    .map(|t| t.contains_key("seed"))
                    .unwrap_or(false);
                let mut s = Self::from_toml_file(path)?;
                if !has_seed {
                    s.seed = seed;
                }
                s
            }
        };
        spec.validate(&format!("--faults {arg}"))?;
        Ok(spec)
    }

    /// Check every value; `what` names where the spec came from.
    ///
    /// # Errors
    /// [`RunError::Config`]: a share outside `[0, 1]` (or NaN), a shape
    /// that is not finite and positive (`max_jump_m`, `max_jump_rad` and
    /// `max_delay_s` may be 0).
    pub fn validate(&self, what: &str) -> Result<()> {
        for k in FAULT_KINDS {
            let v = self.share(k).unwrap_or(f64::NAN);
            if !(0.0..=1.0).contains(&v) {
                return Err(RunError::Config(format!(
                    "{what}: {k} = {v} must be a share in [0, 1]"
                )));
            }
        }
        for (name, v, zero_ok) in [
            ("torque_gap_s", self.torque_gap_s, false),
            ("jump_window_s", self.jump_window_s, false),
            ("max_jump_m", self.max_jump_m, true),
            ("max_jump_rad", self.max_jump_rad, true),
            ("max_delay_s", self.max_delay_s, true),
        ] {
            let ok = v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0));
            if !ok {
                return Err(RunError::Config(format!(
                    "{what}: {name} = {v} must be finite and {}",
                    if zero_ok { "not negative" } else { "positive" }
                )));
            }
        }
        Ok(())
    }

    /// Whether any share is above 0.
    pub fn is_active(&self) -> bool {
        FAULT_KINDS
            .iter()
            .any(|k| self.share(k).is_some_and(|v| v > 0.0))
    }

    /// `stereo_drop 20 %, ...` for people.
    pub fn describe(&self) -> String {
        let shares: Vec<String> = FAULT_KINDS
            .iter()
            .map(|k| format!("{k} {:.0} %", 100.0 * self.share(k).unwrap_or(0.0)))
            .collect();
        format!("{} (fault seed {})", shares.join(", "), self.seed)
    }

    /// The random stream of one kind.
    fn rng(&self, kind: u64) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(self.seed ^ kind.wrapping_mul(0x9e37_79b9_7f4a_7c15))
    }
}

/// What happens to one stereo frame when the learner fetches it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FrameFault {
    /// Delivered as rendered or read.
    None,
    /// Never arrives (a dropped frame).
    Drop,
    /// Arrives with every range pixel NaN.
    BlankRange,
}

/// The per-frame faults of a run, applied by [`FaultyFrames`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FaultPlan {
    /// One entry per stereo frame index.
    pub frames: Vec<FrameFault>,
}

impl FaultPlan {
    /// The fault of frame `k` (frames beyond the plan: none).
    pub fn frame(&self, k: usize) -> FrameFault {
        self.frames.get(k).copied().unwrap_or(FrameFault::None)
    }
}

/// Every injected fault, counted by kind.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct InjectedFaults {
    /// Stereo frames dropped (of those the learner uses).
    pub stereo_frames_dropped: usize,
    /// Stereo frames delivered with blank range (of those the learner uses).
    pub range_blanked: usize,
    /// Torque gap windows.
    pub torque_gaps: usize,
    /// Torque samples removed by the gaps.
    pub torque_samples_removed: usize,
    /// Rover time without torque, s.
    pub torque_gap_total_s: f64,
    /// Odometry jumps.
    pub odometry_jumps: usize,
    /// Largest jump of the position estimate, m.
    pub largest_jump_m: f64,
    /// Samples stamped with their predecessor's time, per stream.
    pub duplicate_timestamps: BTreeMap<String, usize>,
    /// Samples delivered out of order, per stream.
    pub out_of_order: BTreeMap<String, usize>,
}

impl InjectedFaults {
    /// Faults of each kind ([`FAULT_KINDS`] order): frames, frames, gap
    /// windows, jumps, samples, samples.
    pub fn by_kind(&self) -> [(&'static str, usize); 6] {
        [
            ("stereo_drop", self.stereo_frames_dropped),
            ("blank_range", self.range_blanked),
            ("torque_gap", self.torque_gaps),
            ("odometry_jump", self.odometry_jumps),
            (
                "duplicate_timestamp",
                self.duplicate_timestamps.values().sum(),
            ),
            ("out_of_order", self.out_of_order.values().sum()),
        ]
    }

    /// Every fault injected.
    pub fn total(&self) -> usize {
        self.by_kind().iter().map(|(_, n)| n).sum()
    }
}

/// Random-stream ids of the kinds (fixed: the same seed keeps its faults).
const RNG_FRAMES: u64 = 1;
const RNG_BLANK: u64 = 2;
const RNG_TORQUE: u64 = 3;
const RNG_JUMP: u64 = 4;
const RNG_DUPLICATE: u64 = 5;
const RNG_ORDER: u64 = 6;

/// Apply `spec` to the sensor side of a run: the streams of `log` in
/// place (torque gaps, odometry jumps, duplicated and out-of-order
/// timestamps) and a plan for its stereo frames (drops, blank range).
/// Returns the plan and the counts; frame faults are counted on the frames
/// a learner using one pair in `range_every` fetches (the plan covers every
/// frame, and does not depend on `range_every`).
pub fn inject(
    spec: &FaultSpec,
    log: &mut SensorLog,
    range_every: usize,
) -> (FaultPlan, InjectedFaults) {
    let mut counts = InjectedFaults::default();
    let n_frames = log.stereo_frames.as_ref().map_or(0, Vec::len);
    let plan = frame_plan(spec, n_frames, range_every, &mut counts);
    if let Some(torque) = log.torque.as_mut() {
        torque_gaps(spec, torque, &mut counts);
    }
    if let Some(odo) = log.odometry.as_mut() {
        odometry_jumps(spec, odo, &mut counts);
    }
    // Timestamp faults, stream by stream (one random stream per kind,
    // consumed in this fixed order).
    let mut dup = spec.rng(RNG_DUPLICATE);
    let mut order = spec.rng(RNG_ORDER);
    let share = spec.duplicate_timestamp;
    let mut put = |name: &str, n: usize| counts.duplicate_timestamps.insert(name.into(), n);
    if let Some(s) = log.odometry.as_mut() {
        put(
            "odometry",
            duplicate_stamps(share, &mut dup, s, |x| &mut x.t),
        );
    }
    if let Some(s) = log.torque.as_mut() {
        put("torque", duplicate_stamps(share, &mut dup, s, |x| &mut x.t));
    }
    if let Some(s) = log.sinkage_abs.as_mut() {
        put(
            "sinkage_abs",
            duplicate_stamps(share, &mut dup, s, |x| &mut x.t),
        );
    }
    if let Some(s) = log.stereo_frames.as_mut() {
        put("stereo_frames", duplicate_stamps(share, &mut dup, s, |x| x));
    }
    if let Some(s) = log.odometry.as_mut() {
        let n = deliver_late(spec, &mut order, s, |x| x.t);
        counts.out_of_order.insert("odometry".into(), n);
    }
    if let Some(s) = log.torque.as_mut() {
        let n = deliver_late(spec, &mut order, s, |x| x.t);
        counts.out_of_order.insert("torque".into(), n);
    }
    if let Some(s) = log.sinkage_abs.as_mut() {
        let n = deliver_late(spec, &mut order, s, |x| x.t);
        counts.out_of_order.insert("sinkage_abs".into(), n);
    }
    if let Some(s) = log.stereo_frames.as_mut() {
        let n = frames_stamped_early(spec, &mut order, s);
        counts.out_of_order.insert("stereo_frames".into(), n);
    }
    (plan, counts)
}

fn frame_plan(
    spec: &FaultSpec,
    n: usize,
    range_every: usize,
    counts: &mut InjectedFaults,
) -> FaultPlan {
    let mut drop = spec.rng(RNG_FRAMES);
    let mut blank = spec.rng(RNG_BLANK);
    let frames = (0..n)
        .map(|k| {
            // Both draws for every frame: the streams stay aligned.
            let (d, b): (f64, f64) = (drop.random(), blank.random());
            let used = usize::from(terra_system::learner::frame_is_used(k, range_every));
            if d < spec.stereo_drop {
                counts.stereo_frames_dropped += used;
                FrameFault::Drop
            } else if b < spec.blank_range {
                counts.range_blanked += used;
                FrameFault::BlankRange
            } else {
                FrameFault::None
            }
        })
        .collect();
    FaultPlan { frames }
}

/// Window index of `t` from `start` in windows of `len_s`.
fn window_of(t: Timestamp, start: Timestamp, len_s: f64) -> u64 {
    let dt = terra_log::seconds_between(start, t).max(0.0);
    // Saturating: a huge time is the last window.
    (dt / len_s) as u64
}

fn torque_gaps(
    spec: &FaultSpec,
    torque: &mut Vec<terra_log::TorqueSample>,
    c: &mut InjectedFaults,
) {
    let Some(start) = torque.first().map(|s| s.t) else {
        return;
    };
    let Some(last) = torque.iter().map(|s| s.t).max() else {
        return;
    };
    let windows = window_of(last, start, spec.torque_gap_s).saturating_add(1);
    // Drawn lazily per window seen, in window order.
    let mut rng = spec.rng(RNG_TORQUE);
    let mut gap = Vec::new();
    for _ in 0..windows.min(torque.len() as u64 + 1) {
        gap.push(rng.random::<f64>() < spec.torque_gap);
    }
    let before = torque.len();
    torque.retain(|s| {
        let w = window_of(s.t, start, spec.torque_gap_s) as usize;
        !gap.get(w).copied().unwrap_or(false)
    });
    c.torque_samples_removed = before - torque.len();
    c.torque_gaps = gap.iter().filter(|&&g| g).count();
    c.torque_gap_total_s = c.torque_gaps as f64 * spec.torque_gap_s;
}

fn odometry_jumps(spec: &FaultSpec, odo: &mut [terra_log::PoseSample], c: &mut InjectedFaults) {
    let Some(start) = odo.first().map(|s| s.t) else {
        return;
    };
    let mut rng = spec.rng(RNG_JUMP);
    // The offset so far: rotation by `yaw` about the origin, then `shift`.
    let (mut yaw, mut shift) = (0.0_f64, [0.0_f64; 2]);
    let mut window = 0_u64;
    for s in odo.iter_mut() {
        let w = window_of(s.t, start, spec.jump_window_s);
        while window < w {
            window += 1;
            let (u, len, dir, turn): (f64, f64, f64, f64) =
                (rng.random(), rng.random(), rng.random(), rng.random());
            if u >= spec.odometry_jump {
                continue;
            }
            // The jump: a rigid motion about the rover's (already jumped)
            // position at this moment.
            let p = apply(yaw, shift, s.pose.position_m);
            let step_m = spec.max_jump_m * (0.2 + 0.8 * len);
            let angle = std::f64::consts::TAU * dir;
            let d_yaw = spec.max_jump_rad * (2.0 * turn - 1.0);
            let (sn, cs) = d_yaw.sin_cos();
            // new(x) = R(d_yaw) (old(x) - p) + p + step
            let rot = |v: [f64; 2]| [cs * v[0] - sn * v[1], sn * v[0] + cs * v[1]];
            let r_shift = rot([shift[0] - p[0], shift[1] - p[1]]);
            shift = [
                r_shift[0] + p[0] + step_m * angle.cos(),
                r_shift[1] + p[1] + step_m * angle.sin(),
            ];
            yaw += d_yaw;
            c.odometry_jumps += 1;
            c.largest_jump_m = c.largest_jump_m.max(step_m);
        }
        let p = apply(yaw, shift, s.pose.position_m);
        s.pose.position_m[0] = p[0];
        s.pose.position_m[1] = p[1];
        s.pose.yaw_rad += yaw;
    }
}

/// `R(yaw) [x, y] + shift`.
fn apply(yaw: f64, shift: [f64; 2], p: [f64; 3]) -> [f64; 2] {
    let (s, c) = yaw.sin_cos();
    [
        c * p[0] - s * p[1] + shift[0],
        s * p[0] + c * p[1] + shift[1],
    ]
}

/// Stamp a `share` of the samples with their predecessor's (original)
/// time, never two in a row; `t` reaches a sample's timestamp.
fn duplicate_stamps<T>(
    share: f64,
    rng: &mut ChaCha8Rng,
    samples: &mut [T],
    t: impl Fn(&mut T) -> &mut Timestamp,
) -> usize {
    let mut previous: Option<Timestamp> = None;
    let mut n = 0;
    let mut previous_was_duplicate = false;
    for s in samples.iter_mut() {
        let u: f64 = rng.random();
        let stamp = t(s);
        let original = *stamp;
        // Never two in a row: each fault repeats one distinct stamp.
        let hit = !previous_was_duplicate && u < share;
        previous_was_duplicate = false;
        if let Some(p) = previous
            && hit
            && p != original
        {
            *stamp = p;
            n += 1;
            previous_was_duplicate = true;
        }
        previous = Some(original);
    }
    n
}

/// A `share` of the samples arrive late: each is moved behind the samples
/// stamped within a delay (uniform up to `max_delay_s`) after it.
fn deliver_late<T>(
    spec: &FaultSpec,
    rng: &mut ChaCha8Rng,
    samples: &mut Vec<T>,
    time: impl Fn(&T) -> Timestamp,
) -> usize {
    let mut n = 0;
    let mut keyed: Vec<(i64, usize, T)> = std::mem::take(samples)
        .into_iter()
        .enumerate()
        .map(|(i, s)| {
            let (u, d): (f64, f64) = (rng.random(), rng.random());
            let t = time(&s).0;
            let arrival = if u < spec.out_of_order && spec.max_delay_s > 0.0 {
                n += 1;
                // Saturating float-to-int conversion.
                t.saturating_add((d.max(1e-3) * spec.max_delay_s * 1e9) as i64)
            } else {
                t
            };
            (arrival, i, s)
        })
        .collect();
    keyed.sort_by_key(|(a, i, _)| (*a, *i));
    *samples = keyed.into_iter().map(|(_, _, s)| s).collect();
    n
}

/// A `share` of stereo frames (not the first) stamped before the frame
/// before them, by up to `max_delay_s`.
fn frames_stamped_early(spec: &FaultSpec, rng: &mut ChaCha8Rng, times: &mut [Timestamp]) -> usize {
    let mut n = 0;
    let mut previous: Option<Timestamp> = None;
    for t in times.iter_mut() {
        let (u, d): (f64, f64) = (rng.random(), rng.random());
        let original = *t;
        if let Some(p) = previous
            && u < spec.out_of_order
            && spec.max_delay_s > 0.0
        {
            *t = Timestamp(p.0.saturating_sub((d.max(1e-3) * spec.max_delay_s * 1e9) as i64));
            n += 1;
        }
        previous = Some(original);
    }
    n
}

/// A frame source with a [`FaultPlan`]'s drops and blank range applied.
pub struct FaultyFrames {
    inner: Box<dyn FrameSource>,
    plan: FaultPlan,
}

impl FaultyFrames {
    /// `inner`'s frames with `plan` applied.
    pub fn new(inner: Box<dyn FrameSource>, plan: FaultPlan) -> Self {
        FaultyFrames { inner, plan }
    }
}

impl FrameSource for FaultyFrames {
    fn frame(&mut self, index: usize) -> std::result::Result<StereoFrame, FrameFetchError> {
        match self.plan.frame(index) {
            FrameFault::Drop => Err(FrameFetchError {
                index,
                kind: FrameFetchErrorKind::Missing,
                message: "dropped by fault injection (stereo_drop)".into(),
            }),
            FrameFault::BlankRange => {
                let mut f = self.inner.frame(index)?;
                f.points_in_camera_m.fill(f32::NAN);
                Ok(f)
            }
            FrameFault::None => self.inner.frame(index),
        }
    }
}

/// What the learner did about the faults (from its report).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct FaultHandling {
    /// Frames skipped as missing (dropped).
    pub frames_skipped_missing: usize,
    /// Frames skipped for having no valid range.
    pub frames_skipped_no_range: usize,
    /// Frames skipped without a pose estimate.
    pub frames_skipped_no_pose: usize,
    /// Slip cycles without a measurement (no torque or no sinkage).
    pub cycles_without_measurement: usize,
    /// Odometry jumps the learner detected.
    pub jumps_detected: usize,
    /// Labels skipped because their interval spans a jump.
    pub labels_across_jump: usize,
    /// Odometry samples the learner rejected.
    pub poses_rejected: usize,
    /// Samples put back in time order, per stream (reorder window).
    pub samples_reordered: BTreeMap<String, usize>,
    /// Samples dropped as duplicated timestamps, per stream.
    pub duplicates_dropped: BTreeMap<String, usize>,
    /// Samples dropped as later than the reorder window, per stream.
    pub late_dropped: BTreeMap<String, usize>,
}

impl FaultHandling {
    /// Read off the learner's report.
    pub fn from_report(r: &LearnerReport) -> Self {
        let per = |f: fn(&terra_system::repair::StreamRepair) -> usize| {
            r.stream_repairs
                .iter()
                .map(|(k, v)| (k.clone(), f(v)))
                .collect()
        };
        FaultHandling {
            frames_skipped_missing: r.frames_dropped,
            frames_skipped_no_range: r.frames_without_range,
            frames_skipped_no_pose: r.frames_without_pose,
            cycles_without_measurement: r
                .proprio_skipped
                .get("no_measurement")
                .copied()
                .unwrap_or(0),
            jumps_detected: r.odometry_jumps.len(),
            labels_across_jump: r.labels_across_jump,
            poses_rejected: r.poses_rejected,
            samples_reordered: per(|s| s.reordered),
            duplicates_dropped: per(|s| s.duplicates_dropped),
            late_dropped: per(|s| s.late_dropped),
        }
    }
}

/// The faults of a run: what was asked, what was injected, what the
/// learner did (in `summary.json` and `run.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaultOutcome {
    /// The spec.
    pub spec: FaultSpec,
    /// Every injected fault by kind.
    pub injected: InjectedFaults,
    /// What the learner did about them.
    pub handled: FaultHandling,
}

fn sum(m: &BTreeMap<String, usize>) -> usize {
    m.values().sum()
}

fn per_stream(m: &BTreeMap<String, usize>) -> String {
    let v: Vec<String> = m
        .iter()
        .filter(|(_, n)| **n > 0)
        .map(|(k, n)| format!("{k} {n}"))
        .collect();
    if v.is_empty() {
        "0".into()
    } else {
        format!("{} ({})", sum(m), v.join(", "))
    }
}

impl FaultOutcome {
    /// One row per kind: `(kind, injected, what the learner did)`.
    pub fn rows(&self) -> Vec<(String, String, String)> {
        let i = &self.injected;
        let h = &self.handled;
        vec![
            (
                "stereo_drop".into(),
                format!("{} frames", i.stereo_frames_dropped),
                format!("{} frames skipped as missing", h.frames_skipped_missing),
            ),
            (
                "blank_range".into(),
                format!("{} frames", i.range_blanked),
                format!(
                    "{} frames skipped: no valid range",
                    h.frames_skipped_no_range
                ),
            ),
            (
                "torque_gap".into(),
                format!(
                    "{} gaps, {:.0} s, {} samples removed",
                    i.torque_gaps, i.torque_gap_total_s, i.torque_samples_removed
                ),
                format!(
                    "{} slip cycles without a measurement",
                    h.cycles_without_measurement
                ),
            ),
            (
                "odometry_jump".into(),
                format!(
                    "{} jumps (largest {:.2} m)",
                    i.odometry_jumps, i.largest_jump_m
                ),
                format!(
                    "{} jumps detected, {} labels across a jump skipped",
                    h.jumps_detected, h.labels_across_jump
                ),
            ),
            (
                "duplicate_timestamp".into(),
                format!("{} samples", per_stream(&i.duplicate_timestamps)),
                format!(
                    "{} dropped as duplicates",
                    per_stream(&h.duplicates_dropped)
                ),
            ),
            (
                "out_of_order".into(),
                format!("{} samples", per_stream(&i.out_of_order)),
                format!(
                    "{} put back in order, {} dropped as late (reorder window), {} poses rejected",
                    per_stream(&h.samples_reordered),
                    per_stream(&h.late_dropped),
                    h.poses_rejected
                ),
            ),
        ]
    }

    /// The rows as a markdown table.
    pub fn markdown(&self) -> String {
        let mut t = format!(
            "Faults injected into the sensor side ({}; truth untouched):\n\n| fault | injected | what the learner did |\n|---|---|---|\n",
            self.spec.describe()
        );
        for (k, a, b) in self.rows() {
            t.push_str(&format!("| {k} | {a} | {b} |\n"));
        }
        t
    }

    /// A few lines for the terminal.
    pub fn brief(&self) -> String {
        let mut t = format!(
            "faults: {} injected ({})",
            self.injected.total(),
            self.spec.describe()
        );
        for (k, a, b) in self.rows() {
            t.push_str(&format!("\n  {k}: {a} → {b}"));
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn log() -> SensorLog {
        let mut l = terra_log::sample::rover_log(60.0);
        l.stereo_frames = Some(
            (0..200)
                .map(|k| Timestamp::from_secs_f64(0.3 * k as f64))
                .collect(),
        );
        l
    }

    #[test]
    fn specs_are_validated_and_parsed() {
        assert!(FaultSpec::default().validate("x").is_ok());
        assert!(!FaultSpec::default().is_active());
        assert!(FaultSpec::uniform(0.2, 1).is_active());
        for bad in [-0.1, 1.5, f64::NAN] {
            let e = FaultSpec::uniform(bad, 1).validate("--faults");
            assert!(e.is_err(), "{bad}");
        }
        let e = FaultSpec {
            torque_gap_s: 0.0,
            ..FaultSpec::default()
        }
        .validate("f.toml");
        assert!(e.is_err_and(|e| e.to_string().contains("torque_gap_s")));
        let s = FaultSpec::from_arg("20%", 7).expect("a share");
        assert!((s.stereo_drop - 0.2).abs() < 1e-12 && s.seed == 7);
        assert!(FaultSpec::from_arg("no-such-file.toml", 1).is_err());
        let mut s = FaultSpec::default();
        s.apply_assignment("out_of_order=0.3").expect("assignment");
        assert_eq!(s.out_of_order, 0.3);
        assert!(s.apply_assignment("bogus=0.3").is_err());
        assert!(s.apply_assignment("out_of_order").is_err());
        assert!(s.apply_assignment("out_of_order=x").is_err());
    }

    #[test]
    fn toml_files_name_the_file_and_refuse_unknown_keys()
    -> std::result::Result<(), Box<dyn std::error::Error>> {
        let dir = tempfile::tempdir()?;
        let good = dir.path().join("f.toml");
        std::fs::write(&good, "stereo_drop = 0.25\nmax_delay_s = 0.5\n")?;
        let s = FaultSpec::from_arg(good.to_str().ok_or("path")?, 9)?;
        assert_eq!((s.stereo_drop, s.max_delay_s, s.seed), (0.25, 0.5, 9));
        let bad = dir.path().join("bad.toml");
        std::fs::write(&bad, "stereo_dorp = 0.25\n")?;
        let e = FaultSpec::from_toml_file(&bad).expect_err("unknown key");
        assert!(e.to_string().contains("bad.toml"), "{e}");
        std::fs::write(&bad, "blank_range = 2.0\n")?;
        let e = FaultSpec::from_toml_file(&bad).expect_err("share above 1");
        assert!(e.to_string().contains("blank_range"), "{e}");
        Ok(())
    }

    #[test]
    fn same_seed_same_faults_and_shares_nest() {
        let spec = FaultSpec::uniform(0.3, 5);
        let (mut a, mut b) = (log(), log());
        let (pa, ca) = inject(&spec, &mut a, 1);
        let (pb, cb) = inject(&spec, &mut b, 1);
        assert_eq!(pa, pb);
        assert_eq!(ca, cb);
        // One pair in 3 used: the same plan, frame faults counted on those.
        let (p3, c3) = inject(&spec, &mut log(), 3);
        assert_eq!(p3, pa);
        let drops_used = (0..pa.frames.len())
            .step_by(3)
            .filter(|&k| pa.frame(k) == FrameFault::Drop)
            .count();
        assert_eq!(c3.stereo_frames_dropped, drops_used);
        assert!(
            c3.stereo_frames_dropped < ca.stereo_frames_dropped,
            "{c3:?} {ca:?}"
        );
        assert_eq!(a.odometry, b.odometry);
        assert_eq!(a.torque, b.torque);
        assert!(ca.total() > 0, "{ca:?}");
        // A higher share keeps every dropped frame of the lower one.
        let (pc, _) = inject(&FaultSpec::uniform(0.6, 5), &mut log(), 1);
        for (x, y) in pa.frames.iter().zip(&pc.frames) {
            if *x == FrameFault::Drop {
                assert_eq!(*y, FrameFault::Drop);
            }
        }
        // Another seed, other faults.
        let (pd, _) = inject(&FaultSpec::uniform(0.3, 6), &mut log(), 1);
        assert_ne!(pa, pd);
    }

    #[test]
    fn injected_counts_match_the_streams() {
        let clean = log();
        let mut l = clean.clone();
        let spec = FaultSpec::uniform(0.25, 3);
        let (_, c) = inject(&spec, &mut l, 1);
        let n_torque = clean.torque.as_ref().map_or(0, Vec::len);
        assert_eq!(
            l.torque.as_ref().map_or(0, Vec::len),
            n_torque - c.torque_samples_removed
        );
        // Out-of-order odometry: the stream is no longer sorted.
        let odo = l.odometry.as_ref().expect("odometry");
        assert!(c.out_of_order["odometry"] > 0);
        assert!(odo.windows(2).any(|w| w[1].t < w[0].t));
        // Duplicates: repeated stamps.
        let mut times: Vec<i64> = odo.iter().map(|s| s.t.0).collect();
        times.sort_unstable();
        let before = times.len();
        times.dedup();
        assert_eq!(before - times.len(), c.duplicate_timestamps["odometry"]);
        // Jumps move the odometry away from the clean one for good.
        if c.odometry_jumps > 0 {
            let (a, b) = (
                clean
                    .odometry
                    .as_ref()
                    .and_then(|o| o.last())
                    .map(|s| s.pose.position_m),
                l.odometry
                    .as_ref()
                    .and_then(|o| o.iter().max_by_key(|s| s.t))
                    .map(|s| s.pose.position_m),
            );
            assert_ne!(a, b);
        }
        // Zero shares change nothing.
        let mut z = clean.clone();
        let (p, c0) = inject(&FaultSpec::uniform(0.0, 3), &mut z, 1);
        assert_eq!(c0.total(), 0);
        assert!(p.frames.iter().all(|f| *f == FrameFault::None));
        assert_eq!(z.odometry, clean.odometry);
        assert_eq!(z.torque, clean.torque);
    }
}

//! **Sensor side**: turns the true state records into what TORTOISE's
//! sensors report (App. A, Table A-3), each with its own seeded noise
//! stream. Nothing here changes the truth.
//!
//! * torque (Futek T5160): anti-aliased mean over the sample period, a
//!   per-log bias, white noise, 12-bit quantisation and clipping at the
//!   5.6 N m range;
//! * wheel encoders: motor-side angles quantised to one encoder count;
//! * tilt (Crossbow CXTA02): per-log bias plus white noise;
//! * relative sinkage from the shoulder potentiometer and the tilt sensor
//!   (right strut pair pitch, projected on the wheelbase);
//! * absolute sinkage from the belly camera at 2 Hz: hand-labelled rim
//!   noise and gaps (a two-state Markov chain, likelier where the class
//!   hides the wheel-terrain interface);
//! * odometry: dead reckoning from the three non-instrumented wheels'
//!   encoders with an assumed wheel radius
//!   (error `radius_error`), heading random walk and bias; slip corrupts it.

use terra_core::{Timestamp, frames::Pose};
use terra_log::{
    AbsSinkageSample, EncoderSample, PoseSample, SinkageSample, TiltSample, TorqueSample,
};

use crate::random::{normal, stream, uniform};
use crate::rover::{FL, RL, RR, RoverGeometry};
use crate::scenario::Scenario;
use crate::traverse::TruthSample;

/// The measured streams of a traverse.
#[derive(Debug, Clone)]
pub(crate) struct Measured {
    pub torque: Vec<TorqueSample>,
    pub encoders: Vec<EncoderSample>,
    pub tilt: Vec<TiltSample>,
    pub sinkage_rel: Vec<SinkageSample>,
    pub sinkage_abs: Vec<AbsSinkageSample>,
    pub odometry: Vec<PoseSample>,
    /// Fraction of torque samples at the sensor's range limit.
    pub torque_clipped_fraction: f64,
}

/// Torque reading of a true (anti-aliased) torque: bias, noise, quantisation, clipping.
pub(crate) fn torque_reading(
    true_nm: f64,
    bias_nm: f64,
    noise_nm: f64,
    range_nm: f64,
    adc_bits: u32,
) -> f64 {
    let lsb = 2.0 * range_nm / f64::from(1u32 << adc_bits.min(31));
    let v = ((true_nm + bias_nm + noise_nm) / lsb).round() * lsb;
    v.clamp(-range_nm, range_nm)
}

/// Measure a traverse.
pub(crate) fn measure(
    scenario: &Scenario,
    seed: u64,
    samples: &[TruthSample],
    end: Timestamp,
) -> Measured {
    let s = &scenario.sensors;
    let geom = RoverGeometry::from_scenario(scenario);

    // Torque.
    let mut rng = stream(seed, "sensors.torque", 0);
    let bias = s.torque.bias_nm * normal(&mut rng);
    let mut clipped = 0usize;
    let torque: Vec<TorqueSample> = samples
        .iter()
        .map(|x| {
            let v = torque_reading(
                x.torque_mean_nm,
                bias,
                s.torque.noise_nm * normal(&mut rng),
                s.torque.range_nm,
                s.torque.adc_bits,
            );
            if v.abs() >= s.torque.range_nm {
                clipped += 1;
            }
            TorqueSample {
                t: x.t,
                torque_nm: v,
            }
        })
        .collect();

    // Encoders.
    let count_rad =
        std::f64::consts::TAU / (f64::from(s.odometry.counts_per_motor_rev) * geom.gear_ratio);
    let encoders: Vec<EncoderSample> = samples
        .iter()
        .map(|x| EncoderSample {
            t: x.t,
            angle_rad: x
                .wheel_angle_rad
                .map(|a| (a / count_rad).floor() * count_rad),
        })
        .collect();

    // Tilt.
    let mut rng = stream(seed, "sensors.tilt", 0);
    let (bias_pitch, bias_roll) = (
        s.tilt.bias_rad * normal(&mut rng),
        s.tilt.bias_rad * normal(&mut rng),
    );
    let tilt: Vec<TiltSample> = samples
        .iter()
        .map(|x| TiltSample {
            t: x.t,
            pitch_rad: x.pose.pitch_rad + bias_pitch + s.tilt.noise_rad * normal(&mut rng),
            roll_rad: x.pose.roll_rad + bias_roll + s.tilt.noise_rad * normal(&mut rng),
        })
        .collect();

    // Relative sinkage: right strut pair pitch = body pitch (tilt) + potentiometer.
    let mut rng = stream(seed, "sensors.potentiometer", 0);
    let sinkage_rel: Vec<SinkageSample> = samples
        .iter()
        .zip(&tilt)
        .map(|(x, tl)| {
            let pot =
                x.right_pair_rel_pitch_rad + s.sinkage.potentiometer_noise_rad * normal(&mut rng);
            SinkageSample {
                t: x.t,
                sinkage_m: -geom.wheelbase_m * (tl.pitch_rad + pot).sin(),
            }
        })
        .collect();

    // Absolute sinkage from the belly camera.
    let mut rng = stream(seed, "sensors.belly_camera", 0);
    let rate = s.sinkage.camera_rate_hz;
    let frames = (end.as_secs_f64() * rate).floor() as usize + 1;
    let p_exit = (1.0 / (s.sinkage.gap_mean_s * rate)).min(1.0);
    let mut in_gap = false;
    let sinkage_abs: Vec<AbsSinkageSample> = (0..frames)
        .map(|f| {
            let t = Timestamp::from_secs_f64(f as f64 / rate);
            let idx = ((t.as_secs_f64() * terra_log::PROPRIO_RATE_HZ).round() as usize)
                .min(samples.len() - 1);
            let x = &samples[idx];
            let fraction = (s.sinkage.gap_fraction * x.occlusion).min(0.9);
            let p_enter = (fraction / (1.0 - fraction) * p_exit).min(1.0);
            let u = uniform(&mut rng, 0.0, 1.0);
            in_gap = if in_gap { u >= p_exit } else { u < p_enter };
            let noise = s.sinkage.camera_noise_m * normal(&mut rng);
            AbsSinkageSample {
                t,
                sinkage_m: (!in_gap).then_some(x.sinkage_m + noise),
            }
        })
        .collect();

    // Odometry.
    let mut rng = stream(seed, "sensors.odometry", 0);
    let r_assumed = geom.wheel_radius_m * (1.0 + s.odometry.radius_error);
    let mut yaw = s.odometry.heading_bias_rad * normal(&mut rng);
    let mut pos = [0.0f64; 3];
    let mut prev = encoders.first().map_or([0.0; 4], |e| e.angle_rad);
    let odometry: Vec<PoseSample> = encoders
        .iter()
        .zip(&tilt)
        .map(|(e, tl)| {
            // The rover's software knows it drives the right-front wheel
            // faster on purpose, so dead reckoning uses the other three.
            let d: f64 = [FL, RL, RR]
                .iter()
                .map(|&w| e.angle_rad[w] - prev[w])
                .sum::<f64>()
                / 3.0;
            prev = e.angle_rad;
            let ds = d * r_assumed;
            yaw += s.odometry.heading_noise_rad_per_sqrt_m * ds.abs().sqrt() * normal(&mut rng);
            pos[0] += ds * yaw.cos() * tl.pitch_rad.cos();
            pos[1] += ds * yaw.sin() * tl.pitch_rad.cos();
            pos[2] -= ds * tl.pitch_rad.sin();
            PoseSample {
                t: e.t,
                pose: Pose::from_xyz_rpy(pos, [tl.roll_rad, tl.pitch_rad, yaw]),
            }
        })
        .collect();

    Measured {
        torque_clipped_fraction: clipped as f64 / torque.len().max(1) as f64,
        torque,
        encoders,
        tilt,
        sinkage_rel,
        sinkage_abs,
        odometry,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn torque_clips_at_the_sensor_range() {
        assert_eq!(torque_reading(9.0, 0.0, 0.0, 5.6, 12), 5.6);
        assert_eq!(torque_reading(-9.0, 0.0, 0.0, 5.6, 12), -5.6);
        let v = torque_reading(1.234, 0.0, 0.0, 5.6, 12);
        assert!((v - 1.234).abs() <= 5.6 / 4096.0);
    }
}

//! Scenario files: the TOML description of a simulated field site.
//!
//! A scenario names the terrain (size, height field, layout of classes),
//! each class's geometry and true soil parameters with per-patch scatter,
//! the rover and its drive plan, the sensors and **every difficulty as a
//! named parameter**. `docs/scenarios.md` lists every key, unit and default.
//!
//! Loading is two-phase (ripgrep's low/high args): serde parses the TOML
//! into [`Scenario`] (unknown keys are errors, so typos are caught), then
//! [`Scenario::validate`] checks ranges and consistency. Either phase
//! reports the file, the dotted key and what was expected.

pub mod appearance;
mod camera_spec;

pub use camera_spec::{AppearanceSpec, CameraSpec, LightingSpec, RangeSource};

use serde::{Deserialize, Serialize};
use terra_core::TerrainClass;

use crate::error::{Result, SimError};

/// The built-in scenarios: `(name, TOML text)`.
pub const BUILTINS: [(&str, &str); 3] = [
    ("beach", include_str!("../../scenarios/beach.toml")),
    ("testbed", include_str!("../../scenarios/testbed.toml")),
    ("mars", include_str!("../../scenarios/mars.toml")),
];

/// Longest traverse a scenario may ask for, in samples of the microphone:
/// what one 16-bit WAV file holds (its data length is a 32-bit byte count),
/// 13.5 h of rover time at 44.1 kHz. Memory is no limit: the simulator
/// streams the signal into the file ([`crate::VibrationTarget::Wav`]).
pub const MAX_TRAVERSE_VIBRATION_SAMPLES: u64 = terra_log::MAX_WAV_SAMPLES;
/// Longest testbed experiment, s.
pub const MAX_TESTBED_S: f64 = 50_000.0;
/// Largest number of lattice cells of one height-noise field.
const MAX_NOISE_CELLS: f64 = 2e7;

/// What kind of experiment a scenario describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ScenarioKind {
    /// The TORTOISE rover driving a straight line over a generated terrain.
    #[default]
    Traverse,
    /// The App. C wheel-terrain interaction testbed: single-wheel runs in a bin.
    Testbed,
}

/// A complete scenario. Field docs give units; defaults are TORTOISE's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name, written into the log manifest.
    pub name: String,
    /// One-line description.
    #[serde(default)]
    pub description: String,
    /// `traverse` (rover) or `testbed` (wheel bin).
    #[serde(default)]
    pub kind: ScenarioKind,
    /// The terrain classes present, with geometry and soil (`[[class]]`).
    #[serde(rename = "class")]
    pub classes: Vec<ClassSpec>,
    /// Terrain extent, height field and class layout (traverse only).
    #[serde(default)]
    pub terrain: TerrainSpec,
    /// Rover geometry and mass.
    #[serde(default)]
    pub rover: RoverSpec,
    /// Drive plan: speed, distance, slip behavior.
    #[serde(default)]
    pub drive: DriveSpec,
    /// Sensor rates and noise (every sensor difficulty lives here).
    #[serde(default)]
    pub sensors: SensorSpec,
    /// The wheel testbed runs (testbed only).
    #[serde(default)]
    pub testbed: Option<TestbedSpec>,
    /// Stereo and belly cameras, lighting (traverse only; off by default).
    #[serde(default)]
    pub cameras: CameraSpec,
}

/// One terrain class: what it is, how it is shaped, how it behaves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassSpec {
    /// The class (`sand`, `rock`, `beach_grass`, ...; see `TerrainClass`).
    pub name: TerrainClass,
    /// Surface geometry of this class.
    #[serde(default)]
    pub geometry: GeometrySpec,
    /// True soil parameters and their per-patch scatter.
    pub soil: SoilSpec,
    /// How this class excites the contact microphone.
    #[serde(default)]
    pub vibration: VibrationClassSpec,
    /// Dynamics of the wheel torque on this class.
    #[serde(default)]
    pub torque: TorqueClassSpec,
    /// Probability multiplier for the belly camera losing sight of the
    /// wheel-terrain interface (grass hides it), dimensionless >= 0.
    #[serde(default = "one")]
    pub sinkage_occlusion: f64,
    /// How the class looks to the cameras (`[class.appearance]`).
    #[serde(default)]
    pub appearance: appearance::ClassAppearance,
}

/// Surface geometry of a class (metres).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GeometrySpec {
    /// Height of the class's features above the surrounding surface, m
    /// (rock outcrop height, grass mat thickness; 0 for sand).
    pub relief_m: f64,
    /// Scatter of `relief_m` between features, fraction (coefficient of variation).
    pub relief_scatter: f64,
    /// Horizontal width of a feature's edge, m: small = steep faces.
    pub face_width_m: f64,
    /// Extra small-scale roughness on this class, m (standard deviation).
    pub roughness_m: f64,
    /// Correlation length of that roughness, m.
    pub roughness_wavelength_m: f64,
    /// Ripple (washboard) amplitude, m (half peak-to-peak).
    pub ripple_amplitude_m: f64,
    /// Ripple wavelength, m.
    pub ripple_wavelength_m: f64,
    /// Ripple crest direction relative to the path, radians (0 = crests across the path).
    pub ripple_heading_rad: f64,
}

impl Default for GeometrySpec {
    fn default() -> Self {
        GeometrySpec {
            relief_m: 0.0,
            relief_scatter: 0.0,
            face_width_m: 0.05,
            roughness_m: 0.0,
            roughness_wavelength_m: 0.1,
            ripple_amplitude_m: 0.0,
            ripple_wavelength_m: 0.1,
            ripple_heading_rad: 0.0,
        }
    }
}

/// True soil parameters of a class (Bekker/Wong-Reece, Table 4-1, plus the
/// richer truth model's extras) and their per-20 cm-patch scatter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SoilSpec {
    /// `rigid` (rock: frictional contact, no sinkage) or `deformable`.
    #[serde(default)]
    pub contact: ContactKind,
    /// Cohesive modulus k_c, kPa/m^(n-1) (Bekker).
    #[serde(default)]
    pub kc_kpa: f64,
    /// Frictional modulus k_phi, kPa/m^n (Bekker).
    #[serde(default)]
    pub kphi_kpa: f64,
    /// Sinkage exponent n.
    #[serde(default = "one")]
    pub n: f64,
    /// Wong-Reece coefficient c1 of theta_m = (c1 + c2 i) theta1.
    #[serde(default = "default_c1")]
    pub c1: f64,
    /// Wong-Reece coefficient c2.
    #[serde(default = "default_c2")]
    pub c2: f64,
    /// Cohesion c, kPa.
    #[serde(default)]
    pub cohesion_kpa: f64,
    /// Internal friction angle phi, degrees.
    #[serde(default = "default_phi")]
    pub friction_angle_deg: f64,
    /// Shear deformation modulus K, m.
    #[serde(default = "default_k")]
    pub shear_modulus_m: f64,
    /// Slip-sinkage strength `a >= 0` of the truth model
    /// ([`terra_mech::SoilContact::slip_sinkage_coefficient`]): the sinkage
    /// modulus is divided by `m(i)^n`, `m(i) = 1 + 1.5 a i / (1 - 0.5 i)`;
    /// `a = 1` stands for Lyasko (2010), and no published soil supports
    /// more (docs/chapter4.md).
    #[serde(default)]
    pub slip_sinkage: f64,
    /// Deformable contact: fraction of the grouser height by which the
    /// soil's shearing surface lies outside the rim, in [0, 1] (truth only).
    #[serde(default = "one")]
    pub grouser_shear_efficiency: f64,
    /// Rigid contact: kinetic Coulomb friction coefficient rim/rock.
    #[serde(default = "default_mu_k")]
    pub friction_kinetic: f64,
    /// Rigid contact: extra traction coefficient from grousers interlocking
    /// with rock asperities.
    #[serde(default = "default_interlock")]
    pub grouser_interlock: f64,
    /// Rigid contact: static / kinetic friction ratio (>= 1): sets the
    /// stick-slip amplitude.
    #[serde(default = "default_static_ratio")]
    pub static_friction_ratio: f64,
    /// Rigid contact: slip at which traction reaches 76 % of its limit (creep).
    #[serde(default = "default_slip_saturation")]
    pub slip_saturation: f64,
    /// Rigid contact: rolling resistance coefficient, dimensionless.
    #[serde(default = "default_rr")]
    pub rolling_resistance: f64,
    /// Per-patch scatter: coefficient of variation applied (log-normally,
    /// independently per patch and parameter) to every modulus, cohesion,
    /// K and friction coefficient; friction angle gets `scatter * 10` degrees (rock: friction only).
    #[serde(default)]
    pub scatter: f64,
}

/// How a wheel meets the terrain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ContactKind {
    /// Bekker-type deformable soil (stresses, sinkage).
    #[default]
    Deformable,
    /// Rigid frictional contact (rock): Coulomb friction, stick-slip, no sinkage.
    Rigid,
}

/// How a class excites the contact microphone (2.1; Fig. 2-5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VibrationClassSpec {
    /// Continuous broadband excitation level (rolling/scraping), arbitrary
    /// units relative to full scale per (m/s) of contact speed.
    pub broadband_level: f64,
    /// Corner frequency of that broadband excitation, Hz (low = damped).
    pub broadband_corner_hz: f64,
    /// Rate of random micro-impacts per metre rolled (rock asperities, shells in sand).
    pub impacts_per_m: f64,
    /// Amplitude of a micro-impact, relative units.
    pub impact_level: f64,
    /// Duration of an impact pulse, s (short = sharp, broadband).
    pub impact_duration_s: f64,
    /// Amplitude of a grouser entering the terrain, relative units.
    pub grouser_level: f64,
    /// Damping multiplier of the structural modes while on this class
    /// (>1 widens resonances: sand and grass damp the wheel).
    pub mode_damping: f64,
}

impl Default for VibrationClassSpec {
    fn default() -> Self {
        VibrationClassSpec {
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

/// Wheel-torque dynamics on a class (2.2; what the steady-state model lacks).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TorqueClassSpec {
    /// Time constant of torque build-up after a slip change, s per metre of
    /// shear displacement divided by K (soil shear develops with slip distance).
    pub buildup_s: f64,
    /// Torque ripple at the grouser-passing frequency, fraction of mean torque.
    pub grouser_ripple: f64,
    /// Low-frequency random torque fluctuation (stems snagging, soil
    /// inhomogeneity), fraction of mean torque.
    pub fluctuation: f64,
    /// Correlation time of that fluctuation, s.
    pub fluctuation_time_s: f64,
    /// Share of that fluctuation a wheel spinning in place still meets, in
    /// [0, 1] (it is met in full by rolling onto new ground at 1.5 cm/s or
    /// more, linearly in between): the smaller, the steadier the torque of
    /// an induced-slip spin and the harder the class is to tell from its
    /// mean torque alone.
    pub spin_fluctuation_share: f64,
    /// Elastic wind-up of a compliant contact (grass mats twist before they
    /// slide): natural period / 2 pi of an under-damped second-order
    /// response of the torque, s (0 = none).
    pub compliance_s: f64,
    /// Excavation during pure spin: sinkage growth, m per metre of rim travel.
    pub spin_dig_rate: f64,
}

impl Default for TorqueClassSpec {
    fn default() -> Self {
        TorqueClassSpec {
            buildup_s: 1.0,
            grouser_ripple: 0.05,
            fluctuation: 0.05,
            fluctuation_time_s: 0.5,
            spin_fluctuation_share: 0.3,
            compliance_s: 0.0,
            spin_dig_rate: 0.0,
        }
    }
}

/// Terrain extent, height field and layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TerrainSpec {
    /// Extent along world x (forward), m; the terrain starts 1 m behind the start.
    pub length_m: f64,
    /// Extent along world y (right), m, centred on the path.
    pub width_m: f64,
    /// Height-field and class-raster cell size, m (at most 0.02).
    pub resolution_m: f64,
    /// The class everywhere no feature is painted.
    pub background: Option<TerrainClass>,
    /// Large-scale undulation of the ground, m (standard deviation).
    pub undulation_m: f64,
    /// Wavelength of that undulation, m.
    pub undulation_wavelength_m: f64,
    /// Small-scale roughness everywhere, m (standard deviation).
    pub roughness_m: f64,
    /// Wavelength of that roughness, m.
    pub roughness_wavelength_m: f64,
    /// Features painted over the background, in order (`[[terrain.features]]`).
    pub features: Vec<FeatureSpec>,
}

impl Default for TerrainSpec {
    fn default() -> Self {
        TerrainSpec {
            length_m: 14.0,
            width_m: 3.0,
            resolution_m: 0.02,
            background: None,
            undulation_m: 0.02,
            undulation_wavelength_m: 4.0,
            roughness_m: 0.003,
            roughness_wavelength_m: 0.3,
            features: Vec::new(),
        }
    }
}

/// The shape family of a feature layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FeatureShape {
    /// Smooth irregular blobs.
    Blobs,
    /// Angular outcrops (steep faces set by the class's `face_width_m`).
    Outcrops,
    /// Flat matted patches with ragged edges.
    Mats,
    /// Bands crossing the whole terrain width, roughly across the path.
    Bands,
}

/// One layer of features of a class, placed so that the instrumented
/// (right-front) wheel's track crosses them for about `path_fraction` of its length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureSpec {
    /// The class painted.
    pub class: TerrainClass,
    /// Shape family.
    pub shape: FeatureShape,
    /// Target fraction of the right-front wheel track covered, in [0, 1).
    pub path_fraction: f64,
    /// `[min, max]` extent of one feature along the path, m.
    pub length_m: [f64; 2],
    /// `[min, max]` extent of one feature across the path, m.
    pub width_m: [f64; 2],
    /// No feature of this layer starts before this distance along the path, m.
    #[serde(default)]
    pub first_at_m: f64,
    /// Features also scattered off the track, per square metre (appearance only).
    #[serde(default)]
    pub off_track_per_m2: f64,
}

/// Rover geometry and mass (App. A, Table A-1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RoverSpec {
    /// Total mass, kg (not in the thesis; 12 kg assumed, see docs/scenarios.md).
    pub mass_kg: f64,
    /// Longitudinal position of the centre of mass ahead of the wheelbase centre, m.
    pub com_forward_m: f64,
    /// Height of the centre of mass above the axles, m (load transfer on slopes).
    pub com_height_m: f64,
    /// Wheel diameter, m.
    pub wheel_diameter_m: f64,
    /// Wheel width, m.
    pub wheel_width_m: f64,
    /// Number of grousers per wheel.
    pub grouser_count: u32,
    /// Grouser height, m.
    pub grouser_height_m: f64,
    /// Overall length, m (wheelbase = length - wheel diameter).
    pub length_m: f64,
    /// Overall width, m (track = width - wheel width).
    pub width_m: f64,
    /// Wheel transmission ratio (motor turns per wheel turn).
    pub gear_ratio: f64,
    /// Torsional stiffness between motor and rim (gearbox, torque-sensor
    /// shaft), N m/rad: with static > kinetic friction it sets the stick-slip
    /// period on rock.
    pub drivetrain_stiffness_nm_per_rad: f64,
}

impl Default for RoverSpec {
    fn default() -> Self {
        RoverSpec {
            mass_kg: 12.0,
            com_forward_m: 0.0,
            com_height_m: 0.15,
            wheel_diameter_m: 0.20,
            wheel_width_m: 0.051,
            grouser_count: 20,
            grouser_height_m: 0.01,
            length_m: 0.80,
            width_m: 0.50,
            gear_ratio: 492.0,
            drivetrain_stiffness_nm_per_rad: 8.0,
        }
    }
}

/// The slip-inducing behavior of 2.2.2.1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BehaviorKind {
    /// Normal driving only.
    Normal,
    /// Behavior 1: 11 s normal, then 3 s each at 33 %, 50 %, 67 % slip.
    IncrementalSlip,
    /// Behavior 2: 10 s normal, 1 s stop, 4 s right-front spin.
    StopAndSpin,
}

/// Drive plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DriveSpec {
    /// Commanded rim speed in normal driving, m/s (thesis: 0.03).
    pub speed_m_per_s: f64,
    /// Distance to drive along the path, m.
    pub distance_m: f64,
    /// The slip behavior repeated along the traverse.
    pub behavior: BehaviorKind,
    /// True heading wander from terrain disturbances, rad per sqrt(m) driven.
    pub yaw_wander_rad_per_sqrt_m: f64,
    /// Body-speed jitter of the non-instrumented wheels' slip (terrain
    /// unevenness under them), standard deviation of their slip.
    pub slip_jitter: f64,
}

impl Default for DriveSpec {
    fn default() -> Self {
        DriveSpec {
            speed_m_per_s: 0.03,
            distance_m: 10.0,
            behavior: BehaviorKind::IncrementalSlip,
            yaw_wander_rad_per_sqrt_m: 0.01,
            slip_jitter: 0.02,
        }
    }
}

/// All sensors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct SensorSpec {
    /// Right-front wheel torque sensor (Futek T5160, 5.6 N m).
    pub torque: TorqueSensorSpec,
    /// Contact microphone (Signal Flex SF-20) on the right-front strut.
    pub vibration: VibrationSensorSpec,
    /// Belly camera absolute sinkage and suspension relative sinkage.
    pub sinkage: SinkageSensorSpec,
    /// Two-axis tilt sensor (Crossbow CXTA02).
    pub tilt: TiltSensorSpec,
    /// Wheel encoders and dead-reckoning odometry.
    pub odometry: OdometrySpec,
}

/// Torque sensor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TorqueSensorSpec {
    /// Sample rate, Hz (thesis: 26.7).
    pub rate_hz: f64,
    /// White noise, N m (standard deviation).
    pub noise_nm: f64,
    /// Constant offset drawn once per log, N m (standard deviation).
    pub bias_nm: f64,
    /// Measurement range, N m: readings clip at +-range (thesis: 5.6).
    pub range_nm: f64,
    /// A/D resolution, bits over the full +-range.
    pub adc_bits: u32,
}

impl Default for TorqueSensorSpec {
    fn default() -> Self {
        TorqueSensorSpec {
            rate_hz: 26.7,
            noise_nm: 0.04,
            bias_nm: 0.02,
            range_nm: 5.6,
            adc_bits: 12,
        }
    }
}

/// Contact microphone.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VibrationSensorSpec {
    /// Sample rate, Hz (thesis: 44100).
    pub sample_rate_hz: u32,
    /// Class overlap in [0, 1]: blends each class's excitation parameters
    /// toward the mean over classes (0 = as specified, 1 = identical).
    pub class_overlap: f64,
    /// Per-patch log-normal scatter of the excitation levels (coefficient of variation).
    pub excitation_scatter: f64,
    /// Microphone/preamp white noise, fraction of full scale (RMS).
    pub mic_noise: f64,
    /// Mains hum (60 Hz and harmonics) from the laptop input, fraction of full scale.
    pub hum: f64,
    /// Motor and gearbox tone level, fraction of full scale per N m of load (plus a base).
    pub motor_tone: f64,
    /// Overall gain from excitation to the 16-bit full scale.
    pub gain: f64,
    /// Per-log relative scatter of the structural-mode frequencies
    /// (microphone and strut mounting differ between data sets), fraction.
    pub mode_scatter: f64,
}

impl Default for VibrationSensorSpec {
    fn default() -> Self {
        VibrationSensorSpec {
            sample_rate_hz: 44_100,
            class_overlap: 0.35,
            excitation_scatter: 0.35,
            mic_noise: 0.002,
            hum: 0.001,
            motor_tone: 0.01,
            gain: 1.0,
            mode_scatter: 0.015,
        }
    }
}

/// Sinkage measurement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SinkageSensorSpec {
    /// Belly camera frame rate, Hz (thesis: 2).
    pub camera_rate_hz: f64,
    /// Absolute sinkage measurement noise, m (standard deviation; hand-labelled rim).
    pub camera_noise_m: f64,
    /// Fraction of frames in which the wheel-terrain interface is not visible.
    pub gap_fraction: f64,
    /// Mean duration of a gap, s.
    pub gap_mean_s: f64,
    /// Suspension potentiometer noise, rad (standard deviation).
    pub potentiometer_noise_rad: f64,
    /// Relative-sinkage stream rate, Hz.
    pub relative_rate_hz: f64,
}

impl Default for SinkageSensorSpec {
    fn default() -> Self {
        SinkageSensorSpec {
            camera_rate_hz: 2.0,
            camera_noise_m: 0.002,
            gap_fraction: 0.1,
            gap_mean_s: 2.0,
            potentiometer_noise_rad: 0.002,
            relative_rate_hz: 26.7,
        }
    }
}

/// Tilt sensor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TiltSensorSpec {
    /// Sample rate, Hz (thesis: 26.7).
    pub rate_hz: f64,
    /// White noise, rad (standard deviation).
    pub noise_rad: f64,
    /// Constant bias per axis drawn once per log, rad (standard deviation).
    pub bias_rad: f64,
}

impl Default for TiltSensorSpec {
    fn default() -> Self {
        TiltSensorSpec {
            rate_hz: 26.7,
            noise_rad: 0.003,
            bias_rad: 0.005,
        }
    }
}

/// Encoders and odometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OdometrySpec {
    /// Encoder and odometry rate, Hz.
    pub rate_hz: f64,
    /// Encoder counts per motor revolution (magnetic encoder).
    pub counts_per_motor_rev: u32,
    /// Error of the wheel radius the odometry assumes, fraction (e.g. 0.02).
    pub radius_error: f64,
    /// Heading random walk of the dead-reckoned pose, rad per sqrt(m).
    pub heading_noise_rad_per_sqrt_m: f64,
    /// Constant heading bias drawn once per log, rad (standard deviation).
    pub heading_bias_rad: f64,
}

impl Default for OdometrySpec {
    fn default() -> Self {
        OdometrySpec {
            rate_hz: 26.7,
            counts_per_motor_rev: 16,
            radius_error: 0.01,
            heading_noise_rad_per_sqrt_m: 0.01,
            heading_bias_rad: 0.005,
        }
    }
}

/// The wheel-terrain testbed of App. C and its runs (4.3.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TestbedSpec {
    /// Wheel diameter, m (black plastic wheel: 0.20).
    #[serde(default = "default_tb_diameter")]
    pub wheel_diameter_m: f64,
    /// Wheel width, m (0.048).
    #[serde(default = "default_tb_width")]
    pub wheel_width_m: f64,
    /// Bin length, m (0.90).
    #[serde(default = "default_tb_bin")]
    pub bin_length_m: f64,
    /// Carriage (wheel forward) speed, m/s (max 0.05).
    #[serde(default = "default_tb_speed")]
    pub carriage_speed_m_per_s: f64,
    /// Torque sensor range, N m (Cooper LXT 982: 7).
    #[serde(default = "default_tb_torque_range")]
    pub torque_range_nm: f64,
    /// Torque noise, N m.
    #[serde(default = "default_tb_torque_noise")]
    pub torque_noise_nm: f64,
    /// Six-axis force sensor noise on drawbar pull, N (JR3).
    #[serde(default = "default_tb_force_noise")]
    pub force_noise_n: f64,
    /// Linear potentiometer sinkage noise, m.
    #[serde(default = "default_tb_sinkage_noise")]
    pub sinkage_noise_m: f64,
    /// Sample rate of all testbed streams, Hz.
    #[serde(default = "default_tb_rate")]
    pub rate_hz: f64,
    /// `[min, max]` of the low slip ratio (thesis: 0.04-0.23).
    #[serde(default = "default_low_slip")]
    pub low_slip: [f64; 2],
    /// `[min, max]` of the high slip ratio (thesis: 0.2-0.5).
    #[serde(default = "default_high_slip")]
    pub high_slip: [f64; 2],
    /// Repetitions of each terrain/load/slip combination (thesis: at least 2).
    #[serde(default = "default_repeats")]
    pub repeats: u32,
    /// Terrain/load combinations (`[[testbed.combos]]`).
    pub combos: Vec<TestbedCombo>,
}

/// One terrain/load combination of 4.3.1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TestbedCombo {
    /// Terrain class in the bin.
    pub class: TerrainClass,
    /// Vertical load, N.
    pub load_n: f64,
}

fn one() -> f64 {
    1.0
}
fn default_c1() -> f64 {
    0.3
}
fn default_c2() -> f64 {
    0.35
}
fn default_phi() -> f64 {
    30.0
}
fn default_k() -> f64 {
    0.02
}
fn default_mu_k() -> f64 {
    0.65
}
fn default_interlock() -> f64 {
    0.25
}
fn default_static_ratio() -> f64 {
    1.25
}
fn default_slip_saturation() -> f64 {
    0.05
}
fn default_rr() -> f64 {
    0.03
}
fn default_tb_diameter() -> f64 {
    0.20
}
fn default_tb_width() -> f64 {
    0.048
}
fn default_tb_bin() -> f64 {
    0.90
}
fn default_tb_speed() -> f64 {
    0.015
}
fn default_tb_torque_range() -> f64 {
    7.0
}
fn default_tb_torque_noise() -> f64 {
    0.03
}
fn default_tb_force_noise() -> f64 {
    0.4
}
fn default_tb_sinkage_noise() -> f64 {
    0.0005
}
fn default_tb_rate() -> f64 {
    26.7
}
fn default_low_slip() -> [f64; 2] {
    [0.04, 0.23]
}
fn default_high_slip() -> [f64; 2] {
    [0.2, 0.5]
}
fn default_repeats() -> u32 {
    2
}

impl Scenario {
    /// Parse and validate scenario TOML. `file` names the source in errors.
    ///
    /// # Errors
    /// [`SimError::ScenarioSyntax`] for TOML or type errors and unknown keys,
    /// [`SimError::ScenarioValue`] for out-of-range values.
    ///
    /// # Example
    /// ```
    /// let err = terra_sim::Scenario::from_toml_str("name = 3\n[[class]]\n", "x.toml").unwrap_err();
    /// assert!(err.to_string().contains("x.toml"));
    /// assert!(err.to_string().contains("`name`"));
    /// ```
    pub fn from_toml_str(text: &str, file: &str) -> Result<Scenario> {
        let scenario: Scenario = toml::from_str(text).map_err(|e| SimError::ScenarioSyntax {
            file: file.to_string(),
            key: e
                .span()
                .map_or_else(|| "?".to_string(), |s| key_at_offset(text, s.start)),
            message: e.message().to_string()
                + &e.span().map_or(String::new(), |s| {
                    let (line, col) = line_col(text, s.start);
                    format!(" (line {line}, column {col})")
                }),
        })?;
        scenario.validate(file)?;
        Ok(scenario)
    }

    /// The same scenario with a traverse of `distance_m` metres. Terrain
    /// features that first appear beyond `distance_m` (like mars's drift
    /// after 6 of 12 m) keep their place as a fraction of the traverse, and
    /// the world grows to hold the drive plus the rover and a margin (3 m).
    /// The result is not validated: call [`Scenario::validate`] after any
    /// other changes (a non-positive distance fails there).
    ///
    /// # Example
    /// ```
    /// let mars = terra_sim::Scenario::builtin("mars")?;
    /// let short = mars.clone().shortened(2.0);
    /// assert_eq!(short.drive.distance_m, 2.0);
    /// assert!(short.terrain.length_m >= 5.0);
    /// assert!(short.validate("mars, 2 m").is_ok());
    /// # Ok::<(), terra_sim::SimError>(())
    /// ```
    #[must_use]
    pub fn shortened(mut self, distance_m: f64) -> Scenario {
        let full_m = self.drive.distance_m;
        for f in &mut self.terrain.features {
            if f.first_at_m > distance_m && full_m > 0.0 {
                f.first_at_m *= distance_m / full_m;
            }
        }
        self.drive.distance_m = distance_m;
        self.terrain.length_m = self.terrain.length_m.max(distance_m + 3.0);
        self
    }

    /// A built-in scenario by name (`beach`, `testbed`, `mars`).
    ///
    /// # Errors
    /// When `name` is not a built-in (the error lists them).
    pub fn builtin(name: &str) -> Result<Scenario> {
        match BUILTINS.iter().find(|(n, _)| *n == name) {
            Some((n, text)) => Scenario::from_toml_str(text, &format!("builtin:{n}")),
            None => Err(SimError::UnknownScenario {
                name: name.to_string(),
                builtins: builtin_names(),
                source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such built-in"),
            }),
        }
    }

    /// A built-in name, or else a path to a TOML file.
    ///
    /// # Errors
    /// When neither a built-in nor a readable, valid scenario file.
    pub fn load(name_or_path: &str) -> Result<Scenario> {
        if BUILTINS.iter().any(|(n, _)| *n == name_or_path) {
            return Scenario::builtin(name_or_path);
        }
        let text =
            std::fs::read_to_string(name_or_path).map_err(|source| SimError::UnknownScenario {
                name: name_or_path.to_string(),
                builtins: builtin_names(),
                source,
            })?;
        Scenario::from_toml_str(&text, name_or_path)
    }

    /// Front-to-rear axle distance, m (overall length minus a wheel diameter).
    pub fn rover_wheelbase_m(&self) -> f64 {
        round_nm(self.rover.length_m - self.rover.wheel_diameter_m)
    }

    /// Left-to-right wheel-centre distance, m (overall width minus a wheel width).
    pub fn rover_track_m(&self) -> f64 {
        round_nm(self.rover.width_m - self.rover.wheel_width_m)
    }

    /// The spec of a class, if the scenario defines it.
    pub fn class(&self, class: TerrainClass) -> Option<&ClassSpec> {
        self.classes.iter().find(|c| c.name == class)
    }

    /// Check ranges and consistency.
    ///
    /// # Errors
    /// [`SimError::ScenarioValue`] naming the first offending key.
    pub fn validate(&self, file: &str) -> Result<()> {
        let v = Validator { file };
        if self.classes.is_empty() {
            return Err(v.err("class", "[]", "at least one [[class]] table"));
        }
        for (i, c) in self.classes.iter().enumerate() {
            if self.classes[..i].iter().any(|o| o.name == c.name) {
                return Err(v.err(
                    &format!("class[{i}].name"),
                    c.name,
                    "each class defined once",
                ));
            }
            let k = |s: &str| format!("class[{i}].{s}");
            let s = &c.soil;
            v.range(&k("sinkage_occlusion"), c.sinkage_occlusion, 0.0, 100.0)?;
            v.range(&k("soil.scatter"), s.scatter, 0.0, 1.0)?;
            v.range(&k("soil.friction_kinetic"), s.friction_kinetic, 0.0, 3.0)?;
            v.range(&k("soil.grouser_interlock"), s.grouser_interlock, 0.0, 3.0)?;
            v.range(
                &k("soil.static_friction_ratio"),
                s.static_friction_ratio,
                1.0,
                5.0,
            )?;
            v.range(&k("soil.slip_saturation"), s.slip_saturation, 1e-3, 1.0)?;
            v.range(
                &k("soil.grouser_shear_efficiency"),
                s.grouser_shear_efficiency,
                0.0,
                1.0,
            )?;
            v.range(
                &k("soil.rolling_resistance"),
                s.rolling_resistance,
                0.0,
                1.0,
            )?;
            v.range(&k("soil.c1"), s.c1, 0.0, 1.0)?;
            v.range(&k("soil.c2"), s.c2, 0.0, 1.0)?;
            v.range(&k("soil.cohesion_kpa"), s.cohesion_kpa, 0.0, 1000.0)?;
            v.range(
                &k("soil.friction_angle_deg"),
                s.friction_angle_deg,
                0.0,
                60.0,
            )?;
            v.range(&k("soil.slip_sinkage"), s.slip_sinkage, 0.0, 10.0)?;
            if s.contact == ContactKind::Deformable {
                v.positive(&k("soil.n"), s.n)?;
                v.range(&k("soil.n"), s.n, 0.1, 3.0)?;
                v.positive(&k("soil.shear_modulus_m"), s.shear_modulus_m)?;
                v.range(&k("soil.kc_kpa"), s.kc_kpa, -1e5, 1e6)?;
                v.range(&k("soil.kphi_kpa"), s.kphi_kpa, 0.0, 1e6)?;
                let k_eff = s.kc_kpa / self.rover.wheel_width_m + s.kphi_kpa;
                if k_eff <= 0.0 {
                    return Err(v.err(
                        &k("soil.kphi_kpa"),
                        s.kphi_kpa,
                        "kc_kpa / b + kphi_kpa > 0",
                    ));
                }
            }
            let g = &c.geometry;
            v.range(&k("geometry.relief_m"), g.relief_m, 0.0, 0.5)?;
            v.range(&k("geometry.relief_scatter"), g.relief_scatter, 0.0, 1.0)?;
            v.positive(&k("geometry.face_width_m"), g.face_width_m)?;
            v.range(&k("geometry.roughness_m"), g.roughness_m, 0.0, 0.1)?;
            v.positive(
                &k("geometry.roughness_wavelength_m"),
                g.roughness_wavelength_m,
            )?;
            v.range(
                &k("geometry.ripple_amplitude_m"),
                g.ripple_amplitude_m,
                0.0,
                0.1,
            )?;
            v.positive(&k("geometry.ripple_wavelength_m"), g.ripple_wavelength_m)?;
            v.range(
                &k("geometry.ripple_heading_rad"),
                g.ripple_heading_rad,
                -7.0,
                7.0,
            )?;
            let vb = &c.vibration;
            v.range(
                &k("vibration.broadband_level"),
                vb.broadband_level,
                0.0,
                1e3,
            )?;
            v.range(
                &k("vibration.broadband_corner_hz"),
                vb.broadband_corner_hz,
                10.0,
                20_000.0,
            )?;
            v.range(&k("vibration.impacts_per_m"), vb.impacts_per_m, 0.0, 1e5)?;
            v.range(&k("vibration.impact_level"), vb.impact_level, 0.0, 1e3)?;
            v.range(
                &k("vibration.impact_duration_s"),
                vb.impact_duration_s,
                2.3e-5,
                0.05,
            )?;
            v.range(&k("vibration.grouser_level"), vb.grouser_level, 0.0, 1e3)?;
            v.range(&k("vibration.mode_damping"), vb.mode_damping, 0.1, 20.0)?;
            let t = &c.torque;
            v.positive(&k("torque.buildup_s"), t.buildup_s)?;
            v.range(&k("torque.grouser_ripple"), t.grouser_ripple, 0.0, 1.0)?;
            v.range(&k("torque.fluctuation"), t.fluctuation, 0.0, 1.0)?;
            v.positive(&k("torque.fluctuation_time_s"), t.fluctuation_time_s)?;
            v.range(
                &k("torque.spin_fluctuation_share"),
                t.spin_fluctuation_share,
                0.0,
                1.0,
            )?;
            v.range(&k("torque.compliance_s"), t.compliance_s, 0.0, 10.0)?;
            v.range(&k("torque.spin_dig_rate"), t.spin_dig_rate, 0.0, 1.0)?;
            if let Err((key, value, expected)) = c.appearance.check(&k("appearance")) {
                return Err(v.err(&key, value, &expected));
            }
        }
        let r = &self.rover;
        v.positive("rover.mass_kg", r.mass_kg)?;
        v.range("rover.wheel_diameter_m", r.wheel_diameter_m, 0.02, 2.0)?;
        v.range("rover.wheel_width_m", r.wheel_width_m, 0.005, 1.0)?;
        v.range(
            "rover.grouser_height_m",
            r.grouser_height_m,
            0.0,
            r.wheel_diameter_m / 4.0,
        )?;
        if r.grouser_count == 0 || r.grouser_count > 200 {
            return Err(v.err(
                "rover.grouser_count",
                r.grouser_count,
                "an integer in [1, 200]",
            ));
        }
        v.range("rover.length_m", r.length_m, r.wheel_diameter_m * 1.5, 10.0)?;
        v.range("rover.width_m", r.width_m, r.wheel_width_m * 2.0, 10.0)?;
        v.positive("rover.gear_ratio", r.gear_ratio)?;
        v.range("rover.com_height_m", r.com_height_m, 0.0, 2.0)?;
        v.range(
            "rover.drivetrain_stiffness_nm_per_rad",
            r.drivetrain_stiffness_nm_per_rad,
            0.1,
            1e4,
        )?;
        v.range(
            "rover.com_forward_m",
            r.com_forward_m,
            -(r.length_m - r.wheel_diameter_m) / 2.0,
            (r.length_m - r.wheel_diameter_m) / 2.0,
        )?;

        let s = &self.sensors;
        v.range("sensors.torque.rate_hz", s.torque.rate_hz, 1.0, 1000.0)?;
        v.range("sensors.torque.noise_nm", s.torque.noise_nm, 0.0, 10.0)?;
        v.range("sensors.torque.bias_nm", s.torque.bias_nm, 0.0, 10.0)?;
        v.positive("sensors.torque.range_nm", s.torque.range_nm)?;
        if !(4..=24).contains(&s.torque.adc_bits) {
            return Err(v.err(
                "sensors.torque.adc_bits",
                s.torque.adc_bits,
                "an integer in [4, 24]",
            ));
        }
        let vib = &s.vibration;
        if !(8_000..=192_000).contains(&vib.sample_rate_hz) {
            return Err(v.err(
                "sensors.vibration.sample_rate_hz",
                vib.sample_rate_hz,
                "an integer in [8000, 192000] Hz",
            ));
        }
        v.range(
            "sensors.vibration.class_overlap",
            vib.class_overlap,
            0.0,
            1.0,
        )?;
        v.range(
            "sensors.vibration.excitation_scatter",
            vib.excitation_scatter,
            0.0,
            2.0,
        )?;
        v.range("sensors.vibration.mic_noise", vib.mic_noise, 0.0, 1.0)?;
        v.range("sensors.vibration.hum", vib.hum, 0.0, 1.0)?;
        v.range("sensors.vibration.motor_tone", vib.motor_tone, 0.0, 1.0)?;
        v.range("sensors.vibration.mode_scatter", vib.mode_scatter, 0.0, 0.2)?;
        v.positive("sensors.vibration.gain", vib.gain)?;
        let sk = &s.sinkage;
        v.range(
            "sensors.sinkage.camera_rate_hz",
            sk.camera_rate_hz,
            0.1,
            100.0,
        )?;
        v.range(
            "sensors.sinkage.camera_noise_m",
            sk.camera_noise_m,
            0.0,
            0.1,
        )?;
        v.range("sensors.sinkage.gap_fraction", sk.gap_fraction, 0.0, 0.95)?;
        v.positive("sensors.sinkage.gap_mean_s", sk.gap_mean_s)?;
        v.range(
            "sensors.sinkage.potentiometer_noise_rad",
            sk.potentiometer_noise_rad,
            0.0,
            0.5,
        )?;
        v.range(
            "sensors.sinkage.relative_rate_hz",
            sk.relative_rate_hz,
            0.1,
            1000.0,
        )?;
        v.range("sensors.tilt.rate_hz", s.tilt.rate_hz, 0.1, 1000.0)?;
        v.range("sensors.tilt.noise_rad", s.tilt.noise_rad, 0.0, 0.5)?;
        v.range("sensors.tilt.bias_rad", s.tilt.bias_rad, 0.0, 0.5)?;
        let o = &s.odometry;
        v.range("sensors.odometry.rate_hz", o.rate_hz, 0.1, 1000.0)?;
        if o.counts_per_motor_rev == 0 {
            return Err(v.err(
                "sensors.odometry.counts_per_motor_rev",
                0,
                "a positive integer",
            ));
        }
        v.range("sensors.odometry.radius_error", o.radius_error, -0.5, 0.5)?;
        v.range(
            "sensors.odometry.heading_noise_rad_per_sqrt_m",
            o.heading_noise_rad_per_sqrt_m,
            0.0,
            1.0,
        )?;
        v.range(
            "sensors.odometry.heading_bias_rad",
            o.heading_bias_rad,
            0.0,
            1.0,
        )?;

        if let Err((key, value, expected)) = self.cameras.check() {
            return Err(v.err(&key, value, &expected));
        }
        match self.kind {
            ScenarioKind::Traverse => self.validate_traverse(&v),
            ScenarioKind::Testbed => self.validate_testbed(&v),
        }
    }

    fn validate_traverse(&self, v: &Validator<'_>) -> Result<()> {
        let t = &self.terrain;
        v.range("terrain.resolution_m", t.resolution_m, 0.002, 0.02)?;
        v.range("terrain.length_m", t.length_m, 1.0, 1000.0)?;
        v.range("terrain.width_m", t.width_m, 1.0, 200.0)?;
        if (t.length_m / t.resolution_m) * (t.width_m / t.resolution_m) > 5e7 {
            return Err(v.err(
                "terrain.resolution_m",
                t.resolution_m,
                "at most 5e7 height-field cells (coarser resolution or smaller terrain)",
            ));
        }
        v.range("terrain.undulation_m", t.undulation_m, 0.0, 1.0)?;
        v.positive("terrain.undulation_wavelength_m", t.undulation_wavelength_m)?;
        v.range("terrain.roughness_m", t.roughness_m, 0.0, 0.1)?;
        v.positive("terrain.roughness_wavelength_m", t.roughness_wavelength_m)?;
        let Some(bg) = t.background else {
            return Err(v.err(
                "terrain.background",
                "(missing)",
                "the name of a class defined in [[class]]",
            ));
        };
        if self.class(bg).is_none() {
            return Err(v.err("terrain.background", bg, "a class defined in [[class]]"));
        }
        if self
            .class(bg)
            .is_some_and(|c| c.soil.contact == ContactKind::Rigid)
        {
            return Err(v.err(
                "terrain.background",
                bg,
                "a deformable class (rigid background leaves nowhere to sink)",
            ));
        }
        let mut total = 0.0;
        for (i, f) in t.features.iter().enumerate() {
            let k = |s: &str| format!("terrain.features[{i}].{s}");
            if self.class(f.class).is_none() {
                return Err(v.err(&k("class"), f.class, "a class defined in [[class]]"));
            }
            v.range(&k("path_fraction"), f.path_fraction, 0.0, 0.9)?;
            total += f.path_fraction;
            for (j, key) in [(0, "length_m"), (1, "width_m")] {
                let r = if j == 0 { f.length_m } else { f.width_m };
                if !(r[0] > 0.0 && r[0] <= r[1] && r[1] < 100.0) {
                    return Err(v.err(
                        &k(key),
                        format!("{r:?}"),
                        "[min, max] with 0 < min <= max < 100 m",
                    ));
                }
            }
            v.range(&k("first_at_m"), f.first_at_m, 0.0, self.drive.distance_m)?;
            v.range(&k("off_track_per_m2"), f.off_track_per_m2, 0.0, 100.0)?;
        }
        if total >= 0.95 {
            return Err(v.err(
                "terrain.features",
                total,
                "path_fraction summing to less than 0.95",
            ));
        }
        let d = &self.drive;
        v.range("drive.speed_m_per_s", d.speed_m_per_s, 0.001, 0.5)?;
        v.range(
            "drive.distance_m",
            d.distance_m,
            0.01,
            t.length_m - 1.0 - self.rover.length_m,
        )?;
        v.range(
            "drive.yaw_wander_rad_per_sqrt_m",
            d.yaw_wander_rad_per_sqrt_m,
            0.0,
            1.0,
        )?;
        v.range("drive.slip_jitter", d.slip_jitter, 0.0, 0.5)?;
        let efficiency = match d.behavior {
            BehaviorKind::Normal => 1.0,
            BehaviorKind::IncrementalSlip => 53.25 / 60.0,
            BehaviorKind::StopAndSpin => 10.0 / 15.0,
        };
        let duration_s = d.distance_m / (d.speed_m_per_s * efficiency);
        let max_s = MAX_TRAVERSE_VIBRATION_SAMPLES as f64
            / f64::from(self.sensors.vibration.sample_rate_hz.max(1));
        if duration_s > max_s {
            return Err(v.err(
                "drive.distance_m",
                d.distance_m,
                &format!(
                    "a traverse of at most {max_s:.0} s at drive.speed_m_per_s, what one \
                     16-bit WAV file holds at sensors.vibration.sample_rate_hz \
                     (this one takes about {duration_s:.0} s)"
                ),
            ));
        }
        // Noise lattices must stay small.
        let too_fine = |w: f64| (t.length_m / w) * (t.width_m / w) > MAX_NOISE_CELLS;
        let expected = "a longer wavelength (at most 2e7 noise cells over the terrain)";
        if too_fine(t.roughness_wavelength_m) {
            return Err(v.err(
                "terrain.roughness_wavelength_m",
                t.roughness_wavelength_m,
                expected,
            ));
        }
        if too_fine(t.undulation_wavelength_m) {
            return Err(v.err(
                "terrain.undulation_wavelength_m",
                t.undulation_wavelength_m,
                expected,
            ));
        }
        for (i, c) in self.classes.iter().enumerate() {
            if too_fine(c.geometry.roughness_wavelength_m) {
                let key = format!("class[{i}].geometry.roughness_wavelength_m");
                return Err(v.err(&key, c.geometry.roughness_wavelength_m, expected));
            }
        }
        Ok(())
    }

    fn validate_testbed(&self, v: &Validator<'_>) -> Result<()> {
        let Some(tb) = &self.testbed else {
            return Err(v.err(
                "testbed",
                "(missing)",
                "a [testbed] table for kind = \"testbed\"",
            ));
        };
        v.range("testbed.wheel_diameter_m", tb.wheel_diameter_m, 0.02, 2.0)?;
        v.range("testbed.wheel_width_m", tb.wheel_width_m, 0.005, 1.0)?;
        v.range(
            "testbed.bin_length_m",
            tb.bin_length_m,
            tb.wheel_diameter_m * 2.0,
            100.0,
        )?;
        v.range(
            "testbed.carriage_speed_m_per_s",
            tb.carriage_speed_m_per_s,
            0.001,
            0.05,
        )?;
        v.positive("testbed.torque_range_nm", tb.torque_range_nm)?;
        v.range("testbed.torque_noise_nm", tb.torque_noise_nm, 0.0, 10.0)?;
        v.range("testbed.force_noise_n", tb.force_noise_n, 0.0, 100.0)?;
        v.range("testbed.sinkage_noise_m", tb.sinkage_noise_m, 0.0, 0.1)?;
        v.range("testbed.rate_hz", tb.rate_hz, 1.0, 1000.0)?;
        for (key, r) in [
            ("testbed.low_slip", tb.low_slip),
            ("testbed.high_slip", tb.high_slip),
        ] {
            if !(r[0] >= 0.0 && r[0] <= r[1] && r[1] < 1.0) {
                return Err(v.err(key, format!("{r:?}"), "[min, max] with 0 <= min <= max < 1"));
            }
        }
        if tb.repeats == 0 || tb.repeats > 100 {
            return Err(v.err("testbed.repeats", tb.repeats, "an integer in [1, 100]"));
        }
        let run_s = (tb.bin_length_m - tb.wheel_diameter_m) / tb.carriage_speed_m_per_s + 4.0;
        let total_s = run_s * (tb.combos.len() * 2 * tb.repeats as usize) as f64;
        if total_s > MAX_TESTBED_S {
            return Err(v.err("testbed.repeats", tb.repeats, &format!("fewer runs: at most {MAX_TESTBED_S} s of testbed time (this plan takes about {total_s:.0} s)")));
        }
        if tb.combos.is_empty() {
            return Err(v.err("testbed.combos", "[]", "at least one [[testbed.combos]]"));
        }
        for (i, c) in tb.combos.iter().enumerate() {
            if self.class(c.class).is_none() {
                return Err(v.err(
                    &format!("testbed.combos[{i}].class"),
                    c.class,
                    "a class defined in [[class]]",
                ));
            }
            v.range(
                &format!("testbed.combos[{i}].load_n"),
                c.load_n,
                1.0,
                1000.0,
            )?;
        }
        Ok(())
    }
}

/// Round a length to the nanometre (0.8 - 0.2 prints as 0.6, not 0.6000000000000001).
fn round_nm(x_m: f64) -> f64 {
    (x_m * 1e9).round() / 1e9
}

/// Comma-separated built-in names.
pub fn builtin_names() -> String {
    BUILTINS
        .iter()
        .map(|(n, _)| *n)
        .collect::<Vec<_>>()
        .join(", ")
}

struct Validator<'a> {
    file: &'a str,
}

impl Validator<'_> {
    fn err(&self, key: &str, value: impl std::fmt::Display, expected: &str) -> SimError {
        SimError::ScenarioValue {
            file: self.file.to_string(),
            key: key.to_string(),
            value: value.to_string(),
            expected: expected.to_string(),
        }
    }

    fn range(&self, key: &str, value: f64, min: f64, max: f64) -> Result<()> {
        if value.is_finite() && value >= min && value <= max {
            Ok(())
        } else {
            Err(self.err(key, value, &format!("a number in [{min}, {max}]")))
        }
    }

    fn positive(&self, key: &str, value: f64) -> Result<()> {
        if value.is_finite() && value > 0.0 {
            Ok(())
        } else {
            Err(self.err(key, value, "a positive number"))
        }
    }
}

/// 1-based line and column of a byte offset.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// The dotted key path at a byte offset: the innermost `[table]` /
/// `[[array]]` header above it joined with the key on the offset's line.
fn key_at_offset(text: &str, offset: usize) -> String {
    let offset = offset.min(text.len());
    let mut table = String::new();
    let mut key = String::new();
    let mut pos = 0;
    for line in text.split_inclusive('\n') {
        let trimmed = line.trim();
        let start = pos;
        pos += line.len();
        if trimmed.starts_with('[') {
            if start <= offset && offset < pos {
                // The error is in the header itself.
                return trimmed
                    .trim_matches(|c| c == '[' || c == ']')
                    .trim()
                    .to_string();
            }
            table = trimmed
                .trim_matches(|c| c == '[' || c == ']')
                .trim()
                .to_string();
            key.clear();
        } else if let Some((k, _)) = trimmed.split_once('=')
            && !trimmed.starts_with('#')
        {
            key = k.trim().to_string();
        }
        if start <= offset && offset < pos {
            break;
        }
    }
    match (table.is_empty(), key.is_empty()) {
        (true, true) => "?".to_string(),
        (true, false) => key,
        (false, true) => table,
        (false, false) => format!("{table}.{key}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err_of(text: &str) -> String {
        match Scenario::from_toml_str(text, "bad.toml") {
            Ok(_) => panic!("expected an error"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn builtins_parse_and_validate() -> Result<()> {
        for (name, _) in BUILTINS {
            let s = Scenario::builtin(name)?;
            assert_eq!(s.name, name);
        }
        Ok(())
    }

    #[test]
    fn wrong_type_names_file_and_key() {
        let beach = BUILTINS[0]
            .1
            .replace("range_nm = 5.6", "range_nm = \"big\"");
        let e = err_of(&beach);
        assert!(e.contains("bad.toml"), "{e}");
        assert!(e.contains("sensors.torque.range_nm"), "{e}");
        assert!(e.contains("line"), "{e}");
    }

    #[test]
    fn unknown_key_is_an_error() {
        let beach = BUILTINS[0]
            .1
            .replace("[drive]", "[drive]\nspeeed_m_per_s = 0.03");
        let e = err_of(&beach);
        assert!(
            e.contains("bad.toml") && e.contains("speeed_m_per_s"),
            "{e}"
        );
    }

    #[test]
    fn out_of_range_names_key_and_expectation() {
        let beach = BUILTINS[0]
            .1
            .replace("resolution_m = 0.02", "resolution_m = 0.05");
        let e = err_of(&beach);
        assert!(
            e.contains("terrain.resolution_m") && e.contains("0.05") && e.contains("[0.002, 0.02]"),
            "{e}"
        );
        let beach = BUILTINS[0].1.replace("range_nm = 5.6", "range_nm = -1.0");
        let e = err_of(&beach);
        assert!(
            e.contains("sensors.torque.range_nm") && e.contains("positive"),
            "{e}"
        );
    }

    #[test]
    fn undefined_class_is_rejected() {
        let beach = BUILTINS[0]
            .1
            .replace("background = \"sand\"", "background = \"drift\"");
        let e = err_of(&beach);
        assert!(
            e.contains("terrain.background") && e.contains("drift"),
            "{e}"
        );
    }

    #[test]
    fn not_toml_at_all() {
        let e = err_of("this is = = not toml");
        assert!(e.contains("bad.toml") && e.contains("line 1"), "{e}");
    }

    #[test]
    fn mutated_values_never_panic() {
        // Every numeric value of every built-in, replaced by hostile values:
        // loading returns Ok or a named error, never panics.
        for (name, text) in BUILTINS {
            let lines: Vec<&str> = text.lines().collect();
            for (i, line) in lines.iter().enumerate() {
                let Some((key, value)) = line.split_once('=') else {
                    continue;
                };
                let value = value.trim();
                if value.starts_with('"') || key.trim_start().starts_with('#') {
                    continue;
                }
                for bad in ["-1.0", "0", "1e12", "nan", "-inf", "\"x\"", "[1.0]"] {
                    let mut mutated = lines.clone();
                    let new_line = format!("{key}= {bad}");
                    mutated[i] = &new_line;
                    let text = mutated.join("\n");
                    if let Err(e) = Scenario::from_toml_str(&text, name) {
                        assert!(e.to_string().contains(name), "{e}");
                    }
                }
            }
        }
    }

    #[test]
    fn unknown_builtin_lists_builtins() {
        let e = match Scenario::load("no-such-scenario-or-file") {
            Ok(_) => panic!("expected an error"),
            Err(e) => e.to_string(),
        };
        assert!(e.contains("beach, testbed, mars"), "{e}");
    }
}

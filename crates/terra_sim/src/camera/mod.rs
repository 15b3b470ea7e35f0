//! Cameras: the Videre stereo pair (left image + range) and the belly camera.
//!
//! **Stereo pair** (thesis 3.1.2, App. A): Videre "dual DCAM", 640x480
//! colour, 19 cm baseline, on the mast 90 cm above the terrain, pitched
//! down so terrain from about 1 m to the horizon (20 m and beyond) is in
//! view; 0.66 Hz. Default intrinsics (`[cameras]` keys): 60° horizontal
//! field of view, so `fx = fy = 320 / tan 30° = 554.3 px`, principal point
//! at the image centre `(319.5, 239.5)`, no distortion (rectified);
//! 21° pitch down, so the image spans 2.4° above the horizon to 44.4° below
//! (flat ground from 0.85 m ahead). The left camera is the reference: it
//! sits `baseline/2` left of the mast axis, 0.1 m ahead of the wheelbase
//! centre. Frames are rendered from the rover's **true** pose (the camera
//! sees the world as it is; the learner only gets odometry).
//!
//! **Belly camera** (App. A, Fig. A-4): 320x240 colour, 2 Hz, on the body
//! looking at the right-front wheel and the terrain around it, with its
//! own colour calibration (warmer white balance, different gamma, more
//! noise, vignetting). The rover body and wheels cast shadows.
//!
//! Rendering is ray casting of the height field (`render`). Range comes
//! from `cameras.range`: `"model"` synthesizes it from the true geometry
//! with the error model of `stereo`; `"matched"` renders the right image
//! too (the left camera moved one baseline along its x axis, same light,
//! its own noise stream) and matches the noisy pair with
//! `terra_vision::stereo`, as the rover's computer would.
//! Every random draw comes from a stream named by camera, frame and row, so
//! frames are deterministic whatever the thread count.

mod belly;
pub(crate) mod render;
pub(crate) mod stereo;

use std::sync::{Arc, Mutex};

use ndarray::{Array2, Array3};
use rayon::prelude::*;
use terra_core::Timestamp;
use terra_core::frames::{Isometry, Pose};
use terra_log::{CameraInfo, RigidTransform, StereoFrame};
use terra_vision::camera::{CameraModel, PinholeIntrinsics};
use terra_vision::stereo::{StereoCalibration, StereoMatcher, range_from_rgb_pair};

pub use crate::scenario::{AppearanceSpec, CameraSpec, LightingSpec, RangeSource};

use crate::error::{Result, SimError};
use crate::random::{normal, stream};
use crate::rover::RoverGeometry;
use crate::scenario::Scenario;
use crate::world::World;
pub(crate) use render::TerrainAccel;
use render::{BodyBox, Light, Response, SKY_CODE, Terrain};

/// One rendered stereo frame: the sensor part and the truth part.
#[derive(Debug, Clone, PartialEq)]
pub struct StereoRender {
    /// Left image and measured range (sensor).
    pub frame: StereoFrame,
    /// True class code per pixel, `(h, w)`, 255 = sky (truth).
    pub true_class: Array2<u8>,
    /// True points in the left camera frame, `(h, w, 3)`, NaN = sky (truth).
    pub true_points_in_camera_m: Array3<f32>,
    /// The right image when the range was matched (`cameras.range =
    /// "matched"`), `(h, w, 3)` (sensor).
    pub right_rgb: Option<Array3<u8>>,
}

/// The cameras of a scenario: models, mounting, lighting and response.
#[derive(Debug, Clone)]
pub struct CameraRig {
    /// The `[cameras]` table.
    pub spec: CameraSpec,
    /// Left camera of the stereo pair (the range reference).
    pub stereo_left: CameraModel,
    /// Right camera of the stereo pair: the left one moved `baseline_m`
    /// along the camera's x axis (a rectified pair).
    pub stereo_right: CameraModel,
    /// Belly camera.
    pub belly: CameraModel,
    light: Light,
    stereo_response: Response,
    belly_response: Response,
    bodies: Vec<BodyBox>,
    geometry: RoverGeometry,
    seed: u64,
    /// Matchers with their working memory, one per frame being matched.
    matchers: Arc<Mutex<Vec<StereoMatcher>>>,
    /// The classes' looks (`[class.appearance]`).
    looks: Arc<render::Appearances>,
}

impl CameraRig {
    /// The rig of `scenario` for the data set `seed` (exposure and white
    /// balance scatter per seed).
    ///
    /// # Errors
    /// [`SimError::Log`] naming the camera model error for impossible camera geometry.
    pub fn new(scenario: &Scenario, seed: u64) -> Result<Self> {
        let spec = scenario.cameras.clone();
        let geometry = RoverGeometry::from_scenario(scenario);
        let bad =
            |e: terra_vision::camera::CameraError| SimError::Log(format!("camera model: {e}"));
        let k = PinholeIntrinsics::from_horizontal_fov(
            spec.stereo_width_px,
            spec.stereo_height_px,
            spec.stereo_hfov_deg.to_radians(),
        )
        .map_err(bad)?;
        // Body origin is at axle height, i.e. one wheel radius above flat terrain.
        let mast_z = -(spec.mast_height_m - geometry.wheel_radius_m);
        let stereo_mount = |right_m: f64| {
            CameraModel::new(
                k,
                CameraModel::rover_from_camera_mount(
                    [spec.mast_forward_m, right_m, mast_z],
                    spec.stereo_pitch_down_deg.to_radians(),
                    0.0,
                ),
            )
        };
        let stereo_left = stereo_mount(-spec.baseline_m / 2.0);
        let stereo_right = stereo_mount(spec.baseline_m / 2.0);
        let kb = PinholeIntrinsics::from_horizontal_fov(
            spec.belly_width_px,
            spec.belly_height_px,
            spec.belly_hfov_deg.to_radians(),
        )
        .map_err(bad)?;
        let belly = CameraModel::new(kb, belly::rover_from_belly(&geometry));

        let mut rng = stream(seed, "camera.response", 0);
        let l = &spec.lighting;
        let exposure = l.exposure * (l.exposure_jitter * normal(&mut rng)).exp();
        let wb = l
            .white_balance
            .map(|g| g * (1.0 + l.white_balance_jitter * normal(&mut rng)));
        // Auto-exposure: flat sand (albedo ~0.5, irradiance 1) maps to 0.42 linear.
        let auto = 0.42 / 0.5;
        let stereo_response = Response {
            gain_rgb: wb.map(|g| g * exposure * auto),
            gamma: 2.2,
            noise_dn: spec.pixel_noise_dn,
            vignetting: 0.12,
        };
        let belly_exposure = exposure * (0.1 * normal(&mut rng)).exp();
        let belly_response = Response {
            gain_rgb: [1.10, 1.0, 0.84].map(|g| g * belly_exposure * auto * 0.95),
            gamma: 1.9,
            noise_dn: spec.pixel_noise_dn * 1.8 + 0.5,
            vignetting: 0.35,
        };
        let light = Light::from_spec(&spec.lighting);
        Ok(CameraRig {
            stereo_left,
            stereo_right,
            matchers: Arc::new(Mutex::new(Vec::new())),
            looks: Arc::new(render::Appearances::new(
                scenario
                    .classes
                    .iter()
                    .map(|c| (c.name, c.appearance.clone())),
            )),
            belly,
            light,
            stereo_response,
            belly_response,
            bodies: belly::body_boxes(&geometry),
            geometry,
            spec,
            seed,
        })
    }

    /// `f·B`, px m.
    pub fn f_times_baseline(&self) -> f64 {
        self.stereo_left.intrinsics.fx_px * self.spec.baseline_m
    }

    /// Manifest entries for the cameras that record frames.
    pub fn camera_infos(&self) -> Vec<CameraInfo> {
        let info = |name: &str, folder: &str, rate: f64, cam: &CameraModel, description: String| {
            let k = cam.intrinsics;
            CameraInfo {
                name: name.to_owned(),
                folder: folder.to_owned(),
                rate_hz: rate,
                width_px: k.width_px,
                height_px: k.height_px,
                fx_px: k.fx_px,
                fy_px: k.fy_px,
                cx_px: k.cx_px,
                cy_px: k.cy_px,
                body_from_camera: RigidTransform::from_isometry(&cam.rover_from_camera),
                description,
                stereo_baseline_m: None,
            }
        };
        let s = &self.spec;
        let mut out = Vec::new();
        if s.stereo_rate_hz > 0.0 {
            let mut stereo = info(
                terra_log::STEREO_CAMERA,
                terra_log::camera::STEREO_DIR,
                s.stereo_rate_hz,
                &self.stereo_left,
                match s.range {
                    RangeSource::Model => format!(
                        "Videre dual DCAM left camera, baseline {} m; range from SVS-like stereo: \
                         disparity noise {} px (sigma_z = z^2 sigma_d / (f B)), dropouts where the 7x7 mean \
                         gradient < {} gray levels/px, at occlusions and depth discontinuities, beyond {} m",
                        s.baseline_m, s.disparity_noise_px, s.texture_threshold, s.max_range_m
                    ),
                    RangeSource::Matched => format!(
                        "Videre dual DCAM left camera, baseline {} m; range matched from the rendered \
                         pair by terralearn's semi-global matcher ({} disparities, census {:?}, {:?} paths, \
                         left-right check, uniqueness {} %, speckles < {} px removed), beyond {} m dropped",
                        s.baseline_m,
                        s.matcher.max_disparity,
                        s.matcher.census,
                        s.matcher.paths,
                        s.matcher.uniqueness_percent,
                        s.matcher.speckle_window_px,
                        s.max_range_m
                    ),
                },
            );
            // A matched frame logs its right image too (format v3).
            if s.range == RangeSource::Matched {
                stereo.stereo_baseline_m = Some(s.baseline_m);
            }
            out.push(stereo);
        }
        if s.belly_rate_hz > 0.0 {
            out.push(info(
                terra_log::BELLY_CAMERA,
                terra_log::camera::BELLY_DIR,
                s.belly_rate_hz,
                &self.belly,
                "belly colour CCD viewing the right-front wheel; own colour calibration (warm white balance, gamma 1.9, vignetting)".to_owned(),
            ));
        }
        out
    }

    /// Render stereo frame `k` at the rover's true pose.
    pub(crate) fn render_stereo(
        &self,
        world: &World,
        accel: &TerrainAccel,
        k: usize,
        pose: &Pose,
    ) -> StereoRender {
        let terrain = Terrain::new(world, accel, self.seed)
            .with_color_overlap(self.spec.appearance.color_overlap)
            .with_looks(self.looks.clone());
        let view = render_view(
            &terrain,
            &self.stereo_left,
            pose,
            &self.light,
            &self.stereo_response,
            &self.bodies,
            None,
            (self.seed, "camera.stereo.pixels", k as u64),
        );
        let (w, h) = (view.width, view.height);
        let (points, right_rgb) = match self.spec.range {
            RangeSource::Model => (
                stereo::synthesize_range(&stereo::RangeInput {
                    true_points: &view.points,
                    gray: &view.gray,
                    width: w,
                    height: h,
                    f_times_baseline: self.f_times_baseline(),
                    disparity_noise_px: self.spec.disparity_noise_px,
                    texture_threshold: self.spec.texture_threshold,
                    max_range_m: self.spec.max_range_m,
                    seed: self.seed,
                    frame: k as u64,
                }),
                None,
            ),
            RangeSource::Matched => {
                let right = render_view(
                    &terrain,
                    &self.stereo_right,
                    pose,
                    &self.light,
                    &self.stereo_response,
                    &self.bodies,
                    None,
                    (self.seed, "camera.stereo.right.pixels", k as u64),
                );
                (
                    self.matched_range(&view.rgb, &right.rgb, w, h),
                    Some(right.rgb),
                )
            }
        };
        let true_points: Vec<f32> = view.points.iter().flatten().copied().collect();
        // Invariants: render_view returns w * h pixels of 3 channels.
        StereoRender {
            frame: StereoFrame {
                left_rgb: Array3::from_shape_vec((h, w, 3), view.rgb).expect("h * w * 3 bytes"),
                points_in_camera_m: points,
            },
            true_class: Array2::from_shape_vec((h, w), view.class).expect("h * w codes"),
            true_points_in_camera_m: Array3::from_shape_vec((h, w, 3), true_points)
                .expect("h * w * 3 values"),
            right_rgb: right_rgb
                .map(|rgb| Array3::from_shape_vec((h, w, 3), rgb).expect("h * w * 3 bytes")),
        }
    }

    /// Range from matching the rendered pair as a rig's computer would: the
    /// noisy 8-bit images to gray, [`StereoMatcher`] with `cameras.matcher`,
    /// disparity to camera-frame points, nothing beyond `max_range_m`.
    /// `(h, w, 3)`, NaN where the matcher found nothing.
    fn matched_range(&self, left_rgb: &[u8], right_rgb: &[u8], w: usize, h: usize) -> Array3<f32> {
        let k = self.stereo_left.intrinsics;
        let calibration = StereoCalibration {
            fx_px: k.fx_px,
            fy_px: k.fy_px,
            cx_px: k.cx_px,
            cy_px: k.cy_px,
            baseline_m: self.spec.baseline_m,
        };
        // Reuse a matcher's buffers (a poisoned pool only loses its buffers).
        let pooled = self.matchers.lock().ok().and_then(|mut pool| pool.pop());
        let matched = match pooled {
            Some(m) if m.params() == &self.spec.matcher => Ok(m),
            _ => StereoMatcher::new(self.spec.matcher.clone()),
        }
        .and_then(|mut matcher| {
            let range = range_from_rgb_pair(
                &mut matcher,
                left_rgb,
                right_rgb,
                w,
                h,
                &calibration,
                self.spec.max_range_m,
            );
            if let Ok(mut pool) = self.matchers.lock() {
                pool.push(matcher);
            }
            range
        });
        // Invariant: the scenario check validated the matcher and the
        // calibration, and both images have w x h pixels; were matching
        // still to fail, the frame has no range (as a failed match would).
        let points = matched.unwrap_or_else(|_| vec![[f32::NAN; 3]; w * h]);
        let flat: Vec<f32> = points.iter().flatten().copied().collect();
        Array3::from_shape_vec((h, w, 3), flat).expect("h * w * 3 values")
    }

    /// Render belly frame `k` at the true pose with the right-front wheel at
    /// rotation `wheel_angle_rad`.
    pub(crate) fn render_belly(
        &self,
        world: &World,
        accel: &TerrainAccel,
        k: usize,
        pose: &Pose,
        wheel_angle_rad: f64,
    ) -> Array3<u8> {
        let terrain = Terrain::new(world, accel, self.seed)
            .with_color_overlap(self.spec.appearance.color_overlap)
            .with_looks(self.looks.clone());
        let wheel = belly::Wheel::right_front(&self.geometry, wheel_angle_rad);
        let view = render_view(
            &terrain,
            &self.belly,
            pose,
            &self.light,
            &self.belly_response,
            &self.bodies,
            Some(&wheel),
            (self.seed, "camera.belly.pixels", k as u64),
        );
        // Invariant: render_view returns w * h pixels of 3 channels.
        Array3::from_shape_vec((view.height, view.width, 3), view.rgb).expect("h * w * 3 bytes")
    }
}

/// A rendered view before range synthesis.
struct View {
    width: usize,
    height: usize,
    rgb: Vec<u8>,
    /// Noise-free luminance, gray levels.
    gray: Vec<f32>,
    /// True camera-frame points, NaN = sky.
    points: Vec<[f32; 3]>,
    class: Vec<u8>,
}

/// One rendered image row: RGB bytes, clean gray, true points, class codes.
type ViewRow = (Vec<u8>, Vec<f32>, Vec<[f32; 3]>, Vec<u8>);

/// Ray cast one camera view.
#[allow(clippy::too_many_arguments)]
fn render_view(
    terrain: &Terrain<'_>,
    camera: &CameraModel,
    pose: &Pose,
    light: &Light,
    response: &Response,
    bodies: &[BodyBox],
    wheel: Option<&belly::Wheel>,
    noise_stream: (u64, &str, u64),
) -> View {
    let k = camera.intrinsics;
    let (w, h) = (k.width_px as usize, k.height_px as usize);
    let world_from_rover = pose.world_from_rover();
    let rover_from_world = world_from_rover.inverse();
    let world_from_camera: Isometry = world_from_rover * camera.rover_from_camera;
    let origin = world_from_camera.translation.vector;
    let origin = [origin.x, origin.y, origin.z];
    let rot = world_from_camera.rotation;
    let rot_rover = rover_from_world.rotation;
    let to_rover = |p: [f64; 3]| {
        let q = rover_from_world * nalgebra::Point3::new(p[0], p[1], p[2]);
        [q.x, q.y, q.z]
    };
    let dir_to_rover = |d: [f64; 3]| {
        let q = rot_rover * nalgebra::Vector3::new(d[0], d[1], d[2]);
        [q.x, q.y, q.z]
    };
    let sun_in_rover = dir_to_rover(light.to_sun);
    let sun_slab = render::SlabDir::new(sun_in_rover);
    // Most shadow rays pass nowhere near the rover: one test against the
    // box around all of it first.
    let body_union = BodyBox::union(bodies);
    let half_diag = ((w * w + h * h) as f64).sqrt() / 2.0;
    let (seed, name, index) = noise_stream;

    let rows: Vec<ViewRow> = (0..h)
        .into_par_iter()
        .map(|r| {
            let mut rng = stream(seed, name, index * 65_536 + r as u64);
            let mut rgb = Vec::with_capacity(w * 3);
            let mut gray = Vec::with_capacity(w);
            let mut points = Vec::with_capacity(w);
            let mut class = Vec::with_capacity(w);
            for c in 0..w {
                let pixel = [c as f64, r as f64];
                let ray_c = k.ray_in_camera(pixel);
                let d = rot * nalgebra::Vector3::new(ray_c[0], ray_c[1], ray_c[2]);
                let dir = [d.x, d.y, d.z];
                let hit = terrain.intersect(origin, dir, 0.0, render::MAX_RAY_M);
                let wheel_hit =
                    wheel.and_then(|wh| wh.intersect(to_rover(origin), dir_to_rover(dir)));
                let (radiance, t, code) = match (hit, wheel_hit) {
                    (_, Some(wh)) if hit.is_none_or(|hh| wh.t_m < hh.t_m) => {
                        let n = wh.normal_in_rover;
                        let lambert = (n[0] * sun_in_rover[0]
                            + n[1] * sun_in_rover[1]
                            + n[2] * sun_in_rover[2])
                            .max(0.0);
                        let sky = 0.55 + 0.45 * (-n[2]).max(0.0);
                        let rad = [0, 1, 2].map(|q| {
                            wh.albedo[q]
                                * (light.sun_rgb[q] * lambert * 0.8 + light.sky_rgb[q] * sky)
                        });
                        (rad, wh.t_m, SKY_CODE)
                    }
                    (Some(hh), _) => {
                        let p = hh.point;
                        let n0 = terrain.normal(p[0], p[1]);
                        let code = terrain.class_code(p[0], p[1]);
                        let cos_view = (dir[0] * n0[0] + dir[1] * n0[1] + dir[2] * n0[2])
                            .abs()
                            .max(0.15);
                        let footprint = hh.t_m / k.fx_px / cos_view;
                        // Shading normal averaged over about two pixel footprints
                        // (no ripple moiré where a pixel covers half a ripple or more).
                        let n = if footprint > terrain.res_m() {
                            terrain.normal_over(p[0], p[1], footprint)
                        } else {
                            n0
                        };
                        let alb = terrain.albedo_at(code, p[0], p[1], footprint);
                        let s = light.to_sun;
                        let lambert = (n[0] * s[0] + n[1] * s[1] + n[2] * s[2]).max(0.0);
                        let lit = if lambert > 0.0 {
                            let start = [
                                p[0] + 0.004 * n[0],
                                p[1] + 0.004 * n[1],
                                p[2] + 0.004 * n[2],
                            ];
                            let blocked_by_terrain = terrain.occluded(start, s, 0.0, 20.0);
                            let start_r = to_rover(start);
                            let near_rover =
                                render::ray_box(start_r, &sun_slab, &body_union).is_some();
                            let blocked_by_rover = (near_rover
                                && bodies
                                    .iter()
                                    .any(|b| render::ray_box(start_r, &sun_slab, b).is_some()))
                                || wheel.is_some_and(|wh| {
                                    wh.intersect(start_r, sun_in_rover).is_some()
                                });
                            if blocked_by_terrain || blocked_by_rover {
                                0.0
                            } else {
                                lambert
                            }
                        } else {
                            0.0
                        };
                        let sky = 0.55 + 0.45 * (-n[2]).max(0.0);
                        let rad = [0, 1, 2]
                            .map(|q| alb[q] * (light.sun_rgb[q] * lit + light.sky_rgb[q] * sky));
                        (rad, hh.t_m, code)
                    }
                    (None, _) => (light.sky(dir), f64::NAN, SKY_CODE),
                };
                let radial = (((c as f64 - k.cx_px).powi(2) + (r as f64 - k.cy_px).powi(2)).sqrt())
                    / half_diag;
                let vignette = 1.0 - response.vignetting * radial * radial;
                let clean = [0, 1, 2].map(|q| response.encode(radiance[q], q, vignette));
                gray.push((0.299 * clean[0] + 0.587 * clean[1] + 0.114 * clean[2]) as f32);
                for v in clean {
                    let noisy = v + response.noise_dn * normal(&mut rng);
                    // Round half up, clamped (`round` is a libm call on x86-64's baseline).
                    rgb.push((noisy.clamp(0.0, 255.0) + 0.5) as u8);
                }
                if t.is_finite() && code != SKY_CODE {
                    points.push(ray_c.map(|x| (x * t) as f32));
                } else if t.is_finite() {
                    // The rover's own wheel: a point, but no terrain class.
                    points.push(ray_c.map(|x| (x * t) as f32));
                } else {
                    points.push([f32::NAN; 3]);
                }
                class.push(code);
            }
            (rgb, gray, points, class)
        })
        .collect();
    let mut view = View {
        width: w,
        height: h,
        rgb: Vec::with_capacity(w * h * 3),
        gray: Vec::with_capacity(w * h),
        points: Vec::with_capacity(w * h),
        class: Vec::with_capacity(w * h),
    };
    for (rgb, gray, points, class) in rows {
        view.rgb.extend(rgb);
        view.gray.extend(gray);
        view.points.extend(points);
        view.class.extend(class);
    }
    view
}

/// Frame times `0, 1/rate, ...` up to `end`.
pub(crate) fn frame_times(rate_hz: f64, end: Timestamp) -> Vec<Timestamp> {
    if rate_hz <= 0.0 {
        return Vec::new();
    }
    let end_s = end.as_secs_f64();
    let n = (end_s * rate_hz).floor() as usize + 1;
    (0..n)
        .map(|k| Timestamp::from_secs_f64(k as f64 / rate_hz))
        .filter(|t| *t <= end)
        .collect()
}

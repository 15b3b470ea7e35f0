//! The simulated world: height field, class raster and per-patch soil.
//!
//! **Truth side.** The world is generated from the scenario's `[terrain]`
//! and `[[class]]` tables and one seed:
//!
//! 1. a base surface: large-scale undulation plus small-scale roughness
//!    (seeded value noise);
//! 2. feature layers (`[[terrain.features]]`) painted in order, each a set
//!    of blobs / angular outcrops / ragged mats / cross-path bands placed
//!    so that the right-front wheel's track crosses the layer's class for
//!    about `path_fraction` of its length, plus optional off-track features;
//! 3. per-class geometry on the cells of that class: relief with edges of
//!    width `face_width_m` (steep rock faces, mat edges), class roughness,
//!    ripples (washboard sand);
//! 4. per-20 cm-patch scatter draws for the soil parameters.

use rayon::prelude::*;
use terra_core::{TerrainClass, grid::PatchIndex};
use terra_truth::GridGeometry;

use crate::random::{SimRng, ValueNoise, normal, stream, uniform};
use crate::scenario::{FeatureShape, FeatureSpec, Scenario};
use crate::soil::{PatchScatter, SCATTER_DIMS};

/// Distance of the terrain's rear edge behind the start position, m.
pub const TERRAIN_BEHIND_START_M: f64 = 1.0;

/// The generated world.
#[derive(Debug, Clone)]
pub struct World {
    /// Placement of the height field and class raster.
    pub geometry: GridGeometry,
    /// Surface height, m, positive up, row-major `[row (x)][col (y)]`.
    pub height_m: Vec<f32>,
    /// Class code per cell ([`TerrainClass::code`]).
    pub class_codes: Vec<u8>,
    /// First patch index (forward, right) covered by `scatter`.
    patch_origin: PatchIndex,
    patch_rows: usize,
    patch_cols: usize,
    scatter: Vec<PatchScatter>,
    /// Fractions of the nominal right-front track per class, as generated (sorted by class).
    pub track_fractions: Vec<(TerrainClass, f64)>,
}

/// One placed feature, in its own frame.
#[derive(Debug, Clone)]
struct Feature {
    class: TerrainClass,
    shape: FeatureShape,
    center_m: [f64; 2],
    half_len_m: f64,
    half_wid_m: f64,
    cos_a: f64,
    sin_a: f64,
    /// Boundary modulation: harmonics (k, amplitude, phase) or polygon radii.
    harmonics: Vec<(f64, f64, f64)>,
    /// `Σ |amplitude|` of the harmonics: the largest relative wobble.
    wobble_bound: f64,
    polygon: Vec<f64>,
    relief_m: f64,
}

impl Feature {
    /// Approximate signed distance inside the feature, m (> 0 inside).
    fn depth_m(&self, x_m: f64, y_m: f64) -> f64 {
        let dx = x_m - self.center_m[0];
        let dy = y_m - self.center_m[1];
        let u = dx * self.cos_a + dy * self.sin_a;
        let v = -dx * self.sin_a + dy * self.cos_a;
        if self.shape == FeatureShape::Bands {
            // A band across the path: half-width along u, modulated along v.
            // Beyond the widest the wobble can make it the point is outside
            // whatever the phase: skip the harmonics (most of the world, as
            // a band's box is the whole terrain). The margin keeps the sign
            // of the exact expression below under rounding.
            let widest = self.half_len_m * (1.0 + self.wobble_bound) + 1e-9;
            if u.abs() > widest {
                return widest - u.abs();
            }
            let wobble: f64 = self
                .harmonics
                .iter()
                .map(|(k, a, p)| a * (k * v + p).sin())
                .sum();
            return self.half_len_m * (1.0 + wobble) - u.abs();
        }
        let (un, vn) = (u / self.half_len_m, v / self.half_wid_m);
        let rho = (un * un + vn * vn).sqrt();
        let theta = vn.atan2(un);
        let radius = if self.polygon.is_empty() {
            1.0 + self
                .harmonics
                .iter()
                .map(|(k, a, p)| a * (k * theta + p).cos())
                .sum::<f64>()
        } else {
            let n = self.polygon.len();
            let f = (theta + std::f64::consts::PI) / std::f64::consts::TAU * n as f64;
            let i = (f.floor() as usize) % n;
            let t = f - f.floor();
            self.polygon[i] * (1.0 - t) + self.polygon[(i + 1) % n] * t
        };
        (radius - rho) * self.half_len_m.min(self.half_wid_m)
    }

    fn bbox(&self) -> [f64; 4] {
        if self.shape == FeatureShape::Bands {
            // A band crosses the whole terrain (|y - centre| <= half_wid_m)
            // within its widest extent along u: bound x over that strip.
            let widest = self.half_len_m * (1.0 + self.wobble_bound) + 1e-9;
            let rx = (widest + self.half_wid_m * self.sin_a.abs()) / self.cos_a.abs().max(1e-3);
            let rx = rx.min(1e3) + 1e-6;
            return [
                self.center_m[0] - rx,
                self.center_m[0] + rx,
                self.center_m[1] - 1e3,
                self.center_m[1] + 1e3,
            ];
        }
        let r = 1.6 * self.half_len_m.max(self.half_wid_m);
        [
            self.center_m[0] - r.min(1e3),
            self.center_m[0] + r.min(1e3),
            self.center_m[1] - r.min(1e3),
            self.center_m[1] + r.min(1e3),
        ]
    }
}

impl World {
    /// Generate the world of a traverse scenario from `seed`.
    pub fn generate(scenario: &Scenario, seed: u64) -> World {
        let t = &scenario.terrain;
        let res = t.resolution_m;
        let rows = (t.length_m / res).round() as usize;
        let cols = (t.width_m / res).round() as usize;
        let origin = [-TERRAIN_BEHIND_START_M, -t.width_m / 2.0];
        let geometry = GridGeometry {
            origin_m: origin,
            resolution_m: res,
            rows,
            cols,
        };
        // Invariant: validate() checked the background class exists.
        let background = t.background.unwrap_or(TerrainClass::Sand);
        let track_y_m = track_y_m(scenario);
        let track_x = [
            scenario.rover_wheelbase_m() / 2.0,
            scenario.drive.distance_m + scenario.rover_wheelbase_m() / 2.0,
        ];

        let mut rng = stream(seed, "world.features", 0);
        let mut codes = vec![background.code(); rows * cols];
        let mut features: Vec<Feature> = Vec::new();
        let cell_center = |i: usize, j: usize| {
            (
                origin[0] + (i as f64 + 0.5) * res,
                origin[1] + (j as f64 + 0.5) * res,
            )
        };
        let track_samples: Vec<f64> = {
            let n = ((track_x[1] - track_x[0]) / res).ceil() as usize;
            (0..n)
                .map(|k| track_x[0] + (k as f64 + 0.5) * res)
                .collect()
        };
        let geometry_c = geometry;
        let code_at = |codes: &[u8], x: f64, y: f64| {
            geometry_c.cell_of(x, y).map(|(i, j)| codes[i * cols + j])
        };
        let coverage = |codes: &[u8], class: TerrainClass| {
            let hits = track_samples
                .iter()
                .filter(|&&x| code_at(codes, x, track_y_m) == Some(class.code()))
                .count();
            hits as f64 / track_samples.len().max(1) as f64
        };
        for (layer_index, layer) in t.features.iter().enumerate() {
            let spec = scenario.class(layer.class);
            let relief = spec.map_or(0.0, |c| c.geometry.relief_m);
            let relief_scatter = spec.map_or(0.0, |c| c.geometry.relief_scatter);
            let mut attempts = 0;
            while coverage(&codes, layer.class) < layer.path_fraction && attempts < 400 {
                attempts += 1;
                let current = coverage(&codes, layer.class);
                let mut f = place_feature(
                    &mut rng,
                    layer,
                    track_x,
                    track_y_m,
                    t.width_m,
                    relief,
                    relief_scatter,
                );
                // Shrink a feature that would overshoot the target by much.
                let mut trial = codes.clone();
                paint(&mut trial, &f, &geometry, cols);
                let gain = coverage(&trial, layer.class) - current;
                if gain <= 0.0 {
                    continue;
                }
                let room = layer.path_fraction - current;
                if gain > room + 0.01 {
                    let scale = (room / gain).max(0.3);
                    f.half_len_m *= scale;
                    if f.shape != FeatureShape::Bands {
                        f.half_wid_m *= scale.sqrt();
                    }
                }
                paint(&mut codes, &f, &geometry, cols);
                features.push(f);
            }
            // Off-track features: appearance only, away from the right-front track.
            let area = t.length_m * t.width_m;
            let mut off_rng = stream(seed, "world.off_track", layer_index as u64);
            let count = (layer.off_track_per_m2 * area).round() as usize;
            for _ in 0..count {
                let mut f = place_feature(
                    &mut off_rng,
                    layer,
                    [origin[0], origin[0] + t.length_m],
                    0.0,
                    t.width_m,
                    relief,
                    relief_scatter,
                );
                f.center_m[1] = uniform(&mut off_rng, origin[1], origin[1] + t.width_m);
                let reach = f.half_len_m.max(f.half_wid_m) * 1.6;
                if (f.center_m[1] - track_y_m).abs() < reach + 0.05
                    || f.shape == FeatureShape::Bands
                {
                    continue;
                }
                paint(&mut codes, &f, &geometry, cols);
                features.push(f);
            }
        }

        // Height field.
        let mut hrng = stream(seed, "world.height", 0);
        let extent = [t.length_m, t.width_m];
        let undulation = ValueNoise::new(&mut hrng, origin, extent, t.undulation_wavelength_m);
        let roughness = ValueNoise::new(&mut hrng, origin, extent, t.roughness_wavelength_m);
        let class_noise: Vec<(TerrainClass, ValueNoise, f64)> = scenario
            .classes
            .iter()
            .map(|c| {
                let mut r = stream(seed, "world.class_roughness", u64::from(c.name.code()));
                (
                    c.name,
                    ValueNoise::new(&mut r, origin, extent, c.geometry.roughness_wavelength_m),
                    c.geometry.roughness_m,
                )
            })
            .collect();
        let ripple_phase = ValueNoise::new(&mut hrng, origin, extent, 1.5);
        let mut height = vec![0.0f32; rows * cols];
        height
            .par_chunks_mut(cols.max(1))
            .enumerate()
            .for_each(|(i, row)| {
                for (j, out) in row.iter_mut().enumerate() {
                    let (x, y) = cell_center(i, j);
                    let code = codes[i * cols + j];
                    let mut h =
                        t.undulation_m * undulation.at(x, y) + t.roughness_m * roughness.at(x, y);
                    if let Some((_, noise, amp)) =
                        class_noise.iter().find(|(c, _, _)| c.code() == code)
                    {
                        h += amp * noise.at(x, y);
                    }
                    if let Some(spec) =
                        TerrainClass::from_code(code).and_then(|c| scenario.class(c))
                    {
                        let g = &spec.geometry;
                        if g.ripple_amplitude_m > 0.0 {
                            let along =
                                x * g.ripple_heading_rad.cos() + y * g.ripple_heading_rad.sin();
                            let phase = std::f64::consts::TAU * along / g.ripple_wavelength_m
                                + 1.5 * ripple_phase.at(x, y);
                            // Asymmetric (wind-blown) ripple profile.
                            h += g.ripple_amplitude_m * (phase.sin() + 0.25 * (2.0 * phase).sin());
                        }
                    }
                    *out = h as f32;
                }
            });
        // Feature relief: only where the feature's class is still the top
        // class (a later layer painted over it carries its own relief);
        // overlapping features of one class lift to the higher of the two.
        let mut lift_m = vec![0.0f32; rows * cols];
        for f in &features {
            let Some(spec) = scenario.class(f.class) else {
                continue;
            };
            let face = spec.geometry.face_width_m;
            let [x0, x1, y0, y1] = f.bbox();
            let (i0, i1) = (
                ((x0 - origin[0]) / res).floor().max(0.0) as usize,
                (((x1 - origin[0]) / res).ceil().max(0.0) as usize).min(rows),
            );
            let (j0, j1) = (
                ((y0 - origin[1]) / res).floor().max(0.0) as usize,
                (((y1 - origin[1]) / res).ceil().max(0.0) as usize).min(cols),
            );
            for i in i0..i1 {
                for j in j0..j1 {
                    let (x, y) = cell_center(i, j);
                    let d = f.depth_m(x, y);
                    if d > 0.0 && codes[i * cols + j] == f.class.code() {
                        let s = (d / face).min(1.0);
                        let lift = f.relief_m * s * s * (3.0 - 2.0 * s);
                        let cell = &mut lift_m[i * cols + j];
                        *cell = cell.max(lift as f32);
                    }
                }
            }
        }

        for (h, l) in height.iter_mut().zip(&lift_m) {
            *h += l;
        }

        // Per-patch scatter.
        let patch_origin = PatchIndex::from_position_m(origin[0], origin[1]);
        let patch_end = PatchIndex::from_position_m(origin[0] + t.length_m, origin[1] + t.width_m);
        let patch_rows = (patch_end.forward - patch_origin.forward + 1) as usize;
        let patch_cols = (patch_end.right - patch_origin.right + 1) as usize;
        let mut srng = stream(seed, "world.patch_scatter", 0);
        let scatter = (0..patch_rows * patch_cols)
            .map(|_| {
                let mut z = [0.0; SCATTER_DIMS];
                for v in &mut z {
                    *v = normal(&mut srng);
                }
                z
            })
            .collect();

        let mut world = World {
            geometry,
            height_m: height,
            class_codes: codes,
            patch_origin,
            patch_rows,
            patch_cols,
            scatter,
            track_fractions: Vec::new(),
        };
        let mut fractions: Vec<(TerrainClass, f64)> = Vec::new();
        for &x in &track_samples {
            let c = world.class_at(x, track_y_m);
            match fractions.iter_mut().find(|(k, _)| *k == c) {
                Some((_, n)) => *n += 1.0,
                None => fractions.push((c, 1.0)),
            }
        }
        for (_, n) in &mut fractions {
            *n /= track_samples.len().max(1) as f64;
        }
        fractions.sort_by_key(|a| a.0);
        world.track_fractions = fractions;
        world
    }

    /// Surface height at world `(x, y)`, m (positive up), bilinear; clamps at the edges.
    pub fn height_at(&self, x_m: f64, y_m: f64) -> f64 {
        let g = &self.geometry;
        let fx =
            ((x_m - g.origin_m[0]) / g.resolution_m - 0.5).clamp(0.0, (g.rows - 1) as f64 - 1e-9);
        let fy =
            ((y_m - g.origin_m[1]) / g.resolution_m - 0.5).clamp(0.0, (g.cols - 1) as f64 - 1e-9);
        let (i, j) = (fx as usize, fy as usize);
        let (tx, ty) = (fx - i as f64, fy - j as f64);
        let c = g.cols;
        let h = |a: usize, b: usize| f64::from(self.height_m[a * c + b]);
        let j1 = (j + 1).min(c - 1);
        let i1 = (i + 1).min(g.rows - 1);
        (h(i, j) * (1.0 - ty) + h(i, j1) * ty) * (1.0 - tx)
            + (h(i1, j) * (1.0 - ty) + h(i1, j1) * ty) * tx
    }

    /// Class at world `(x, y)`; the nearest edge cell outside the terrain.
    pub fn class_at(&self, x_m: f64, y_m: f64) -> TerrainClass {
        let g = &self.geometry;
        let i =
            (((x_m - g.origin_m[0]) / g.resolution_m).floor().max(0.0) as usize).min(g.rows - 1);
        let j =
            (((y_m - g.origin_m[1]) / g.resolution_m).floor().max(0.0) as usize).min(g.cols - 1);
        // Invariant: codes are written from TerrainClass::code only.
        TerrainClass::from_code(self.class_codes[i * g.cols + j]).unwrap_or(TerrainClass::Sand)
    }

    /// The scatter draws of the patch containing `(x, y)` (clamped to the terrain).
    pub(crate) fn scatter_at(&self, patch: PatchIndex) -> &PatchScatter {
        let i =
            ((patch.forward - self.patch_origin.forward).max(0) as usize).min(self.patch_rows - 1);
        let j = ((patch.right - self.patch_origin.right).max(0) as usize).min(self.patch_cols - 1);
        &self.scatter[i * self.patch_cols + j]
    }

    /// Every patch of the terrain, row-major from the rear-left corner.
    pub fn patches(&self) -> impl Iterator<Item = PatchIndex> + '_ {
        (0..self.patch_rows).flat_map(move |i| {
            (0..self.patch_cols).map(move |j| PatchIndex {
                forward: self.patch_origin.forward + i as i32,
                right: self.patch_origin.right + j as i32,
            })
        })
    }

    /// The most common class among the cells of a patch (ties: lowest code).
    pub fn dominant_class(&self, patch: PatchIndex) -> Option<TerrainClass> {
        let g = &self.geometry;
        let (cx, cy) = patch.center_m();
        let half = terra_core::grid::PATCH_SIZE_M / 2.0;
        let mut counts = [0u32; 256];
        let mut any = false;
        let steps = (terra_core::grid::PATCH_SIZE_M / g.resolution_m)
            .round()
            .max(1.0) as usize;
        for a in 0..steps {
            for b in 0..steps {
                let x = cx - half + (a as f64 + 0.5) * g.resolution_m;
                let y = cy - half + (b as f64 + 0.5) * g.resolution_m;
                if let Some((i, j)) = g.cell_of(x, y) {
                    counts[usize::from(self.class_codes[i * g.cols + j])] += 1;
                    any = true;
                }
            }
        }
        if !any {
            return None;
        }
        let best = (0..256).max_by_key(|&k| (counts[k], std::cmp::Reverse(k)))?;
        TerrainClass::from_code(best as u8)
    }
}

/// y of the right-front wheel track, m (the rover starts centred on y = 0).
pub(crate) fn track_y_m(scenario: &Scenario) -> f64 {
    scenario.rover_track_m() / 2.0
}

fn place_feature(
    rng: &mut SimRng,
    layer: &FeatureSpec,
    track_x: [f64; 2],
    track_y_m: f64,
    terrain_width_m: f64,
    relief_m: f64,
    relief_scatter: f64,
) -> Feature {
    let len = uniform(rng, layer.length_m[0], layer.length_m[1]);
    let wid = uniform(rng, layer.width_m[0], layer.width_m[1]);
    let start = track_x[0] + layer.first_at_m;
    let x_lo = start + len / 2.0;
    let x_hi = (track_x[1] - len / 2.0).max(x_lo + 1e-3);
    let cx = uniform(rng, x_lo, x_hi);
    let (cy, angle) = match layer.shape {
        FeatureShape::Bands => (0.0, uniform(rng, -0.35, 0.35)),
        _ => (
            track_y_m + uniform(rng, -0.3, 0.3) * wid,
            uniform(rng, -0.6, 0.6),
        ),
    };
    let (amp, kmax) = match layer.shape {
        FeatureShape::Blobs => (0.12, 4),
        FeatureShape::Mats => (0.10, 9),
        FeatureShape::Outcrops => (0.0, 0),
        FeatureShape::Bands => (0.12, 3),
    };
    let harmonics: Vec<(f64, f64, f64)> = (2..=kmax)
        .map(|k| {
            let k = f64::from(k);
            let a = if layer.shape == FeatureShape::Bands {
                amp * normal(rng).abs() / k
            } else {
                amp * normal(rng) / k.sqrt()
            };
            let freq = if layer.shape == FeatureShape::Bands {
                k * std::f64::consts::TAU / terrain_width_m
            } else {
                k
            };
            (freq, a, uniform(rng, 0.0, std::f64::consts::TAU))
        })
        .collect();
    let polygon = if layer.shape == FeatureShape::Outcrops {
        let n = 5 + (rng_index(rng, 5));
        (0..n).map(|_| uniform(rng, 0.75, 1.1)).collect()
    } else {
        Vec::new()
    };
    let relief = relief_m * (1.0 + relief_scatter * normal(rng)).clamp(0.3, 2.0);
    Feature {
        class: layer.class,
        shape: layer.shape,
        center_m: [cx, cy],
        half_len_m: len / 2.0,
        half_wid_m: if layer.shape == FeatureShape::Bands {
            terrain_width_m
        } else {
            wid / 2.0
        },
        cos_a: angle.cos(),
        sin_a: angle.sin(),
        wobble_bound: harmonics.iter().map(|h| h.1.abs()).sum(),
        harmonics,
        polygon,
        relief_m: relief,
    }
}

fn rng_index(rng: &mut SimRng, n: usize) -> usize {
    ((uniform(rng, 0.0, 1.0) * n as f64) as usize).min(n - 1)
}

fn paint(codes: &mut [u8], f: &Feature, g: &GridGeometry, cols: usize) {
    let [x0, x1, y0, y1] = f.bbox();
    let res = g.resolution_m;
    let (i0, i1) = (
        ((x0 - g.origin_m[0]) / res).floor().max(0.0) as usize,
        (((x1 - g.origin_m[0]) / res).ceil().max(0.0) as usize).min(g.rows),
    );
    let (j0, j1) = (
        ((y0 - g.origin_m[1]) / res).floor().max(0.0) as usize,
        (((y1 - g.origin_m[1]) / res).ceil().max(0.0) as usize).min(g.cols),
    );
    if i0 >= i1 {
        return;
    }
    // Rows in parallel (each cell depends on its position only).
    codes[i0 * cols..i1 * cols]
        .par_chunks_mut(cols)
        .enumerate()
        .for_each(|(k, row)| {
            let x = g.origin_m[0] + ((i0 + k) as f64 + 0.5) * res;
            for (j, code) in row.iter_mut().enumerate().take(j1).skip(j0) {
                let y = g.origin_m[1] + (j as f64 + 0.5) * res;
                if f.depth_m(x, y) > 0.0 {
                    *code = f.class.code();
                }
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outcrops_have_steep_faces_and_mats_stand_proud() -> crate::Result<()> {
        let s = Scenario::builtin("beach")?;
        let w = World::generate(&s, 5);
        let g = &w.geometry;
        let (mut rock_slope, mut sand_slope) = (0.0f64, 0.0f64);
        let (mut grass_h, mut grass_n) = (0.0, 0);
        for i in 1..g.rows - 1 {
            for j in 1..g.cols - 1 {
                let h = |a: usize, b: usize| f64::from(w.height_m[a * g.cols + b]);
                let slope = ((h(i + 1, j) - h(i - 1, j))
                    .abs()
                    .max((h(i, j + 1) - h(i, j - 1)).abs()))
                    / (2.0 * g.resolution_m);
                let near = |c: TerrainClass| {
                    (i - 1..=i + 1)
                        .any(|a| (j - 1..=j + 1).any(|b| w.class_codes[a * g.cols + b] == c.code()))
                };
                let code = w.class_codes[i * g.cols + j];
                if code == TerrainClass::Rock.code() {
                    rock_slope = rock_slope.max(slope);
                } else if !near(TerrainClass::Rock) && !near(TerrainClass::BeachGrass) {
                    sand_slope = sand_slope.max(slope);
                }
                let inside = i >= 30 && i + 30 < g.rows && j >= 30 && j + 30 < g.cols;
                if code == TerrainClass::BeachGrass.code() && inside {
                    // Compare with open sand around the mat (same undulation).
                    let around: Vec<f64> = [(i - 30, j), (i + 30, j), (i, j - 30), (i, j + 30)]
                        .into_iter()
                        .filter(|&(a, b)| {
                            w.class_codes[a * g.cols + b] == TerrainClass::Sand.code()
                        })
                        .map(|(a, b)| h(a, b))
                        .collect();
                    if !around.is_empty() {
                        grass_h += h(i, j) - around.iter().sum::<f64>() / around.len() as f64;
                        grass_n += 1;
                    }
                }
            }
        }
        assert!(
            rock_slope > 1.0,
            "outcrop faces should be steeper than 45 deg: {rock_slope}"
        );
        assert!(sand_slope < 0.6, "open sand should be gentle: {sand_slope}");
        assert!(
            grass_n > 100 && grass_h / f64::from(grass_n) > 0.01,
            "mats stand above the sand: {} m over {grass_n} cells",
            grass_h / f64::from(grass_n)
        );
        Ok(())
    }
}

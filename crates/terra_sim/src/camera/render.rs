//! Ray casting the height field: intersection, appearance, lighting.
//!
//! **Geometry.** The world's height field (2 cm cells) is sampled bilinearly.
//! Outside the generated terrain the world is mirrored (reflected at each
//! edge), so a camera looking 20 m ahead over a 13 m x 3 m terrain still sees
//! continuous beach; the truth raster covers only the generated terrain, and
//! the true class image reports the mirrored class that was rendered.
//!
//! **Acceleration.** Four levels of square blocks (4, 16, 64 and 256 cells)
//! hold each block's maximum height dilated over its 8 neighbours, so a ray
//! more than that height above its block may advance by up to one block
//! (mirroring is distance non-increasing, so this is safe everywhere). The
//! march climbs one level after each skip and descends when a level's bound
//! is too close; near the surface the ray advances in half-cell steps that
//! grow with distance, and a primary ray's crossing is refined by three
//! Illinois (modified regula falsi) steps. Shadow rays only ask whether
//! anything is in the way, so they stop at the first bracketed crossing.
//!
//! **Appearance** (DESIGN.md "The simulator is our field site"): sand is
//! uniform gray and nearly textureless; rock is tan/orange with fine texture
//! and steep faces; beach grass is highly textured mixed browns with dark
//! gaps. Texture octaves finer than a pixel's footprint are faded to their
//! mean (a cheap level of detail), so far terrain loses texture as a real
//! camera's does; likewise the shading normal is the height-field slope
//! averaged over about two pixel footprints ([`Terrain::normal_over`]), so
//! sand ripples fade with distance instead of aliasing into moiré. **Lighting:** Lambertian sun with cast shadows (shadow
//! rays through the height field and the rover body) plus hemispherical sky
//! light.

use terra_core::TerrainClass;

use crate::scenario::appearance::{ClassAppearance, Octave, OverlapToward};

use crate::world::World;

/// Cells per block side of the finest acceleration level; each coarser
/// level has blocks [`LEVEL_FACTOR`] times wider.
const BLOCK_CELLS: usize = 4;
/// Block growth from one acceleration level to the next.
const LEVEL_FACTOR: usize = 4;
/// Most acceleration levels (4, 16, 64, 256 cells: 8 cm to 5 m at 2 cm).
const MAX_LEVELS: usize = 4;
/// Fine-march step growth with distance along the ray, m per m.
const FINE_STEP_PER_M: f64 = 0.003;
/// Rays stop after this distance, m.
pub(crate) const MAX_RAY_M: f64 = 40.0;
/// Code of "no terrain" (sky) in class images.
pub(crate) const SKY_CODE: u8 = terra_truth::NO_CLASS_CODE;

/// What ray casting precomputes over a whole world: the acceleration
/// levels, the cell gradients and the highest point. It costs a pass over
/// every height cell (7.5 M cells, about 0.1 s and 60 MB for a 1 km x 3 m
/// world), so it is built once per world and shared by every frame
/// ([`crate::CameraFrames`] holds one).
#[derive(Clone)]
pub(crate) struct TerrainAccel {
    /// Acceleration levels, finest first.
    levels: Vec<Level>,
    /// Per cell, the central-difference height gradient `[dh/dx, dh/dy]`
    /// over one cell either side (mirrored at the edges), m/m: its bilinear
    /// interpolation is the one-cell normal of [`Terrain::normal`] with one
    /// lookup instead of four height samples.
    gradient: Vec<[f32; 2]>,
    /// Global maximum height, m (up).
    max_height_m: f64,
}

impl std::fmt::Debug for TerrainAccel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TerrainAccel")
            .field("levels", &self.levels.len())
            .field("gradient_cells", &self.gradient.len())
            .field("max_height_m", &self.max_height_m)
            .finish()
    }
}

impl TerrainAccel {
    /// The acceleration structure of `world`'s height field.
    pub(crate) fn new(world: &World) -> Self {
        let g = &world.geometry;
        let (rows, cols) = (g.rows, g.cols);
        let mut levels = vec![Level::new(&world.height_m, rows, cols, BLOCK_CELLS)];
        while levels.len() < MAX_LEVELS {
            let cells = levels[levels.len() - 1].cells * LEVEL_FACTOR;
            if cells >= 2 * rows.max(cols) {
                break;
            }
            levels.push(Level::new(&world.height_m, rows, cols, cells));
        }
        let gradient = cell_gradients(&world.height_m, rows, cols, g.resolution_m);
        let max_height_m = f64::from(
            world
                .height_m
                .iter()
                .copied()
                .fold(f32::NEG_INFINITY, f32::max),
        );
        TerrainAccel {
            levels,
            gradient,
            max_height_m,
        }
    }
}

/// The height field prepared for ray casting: a world, its
/// [`TerrainAccel`], and the looks of its classes.
pub(crate) struct Terrain<'a> {
    world: &'a World,
    rows: usize,
    cols: usize,
    res_m: f64,
    /// `1 / res_m`, per m (a multiplication where a division would stall the march).
    per_res: f64,
    origin_m: [f64; 2],
    /// Acceleration levels, finest first.
    levels: &'a [Level],
    /// Per cell height gradients ([`TerrainAccel::gradient`]).
    gradient: &'a [[f32; 2]],
    /// Global maximum height, m (up).
    max_height_m: f64,
    /// Appearance noise salt (from the seed).
    salt: u64,
    /// `cameras.appearance.color_overlap`, in [0, 1].
    color_overlap: f64,
    /// The classes' looks.
    looks: std::sync::Arc<Appearances>,
}

/// Reflect an integer cell index into `[0, n)` (period `2n`). The ray
/// caster calls this four times per height sample: inside the terrain and
/// one reflection away it needs no division.
#[inline]
fn mirror(i: i64, n: usize) -> usize {
    let n = n as i64;
    if (0..n).contains(&i) {
        i as usize
    } else if (-n..0).contains(&i) {
        (-1 - i) as usize
    } else if (n..2 * n).contains(&i) {
        (2 * n - 1 - i) as usize
    } else {
        let p = i.rem_euclid(2 * n);
        (if p < n { p } else { 2 * n - 1 - p }) as usize
    }
}

/// `mirror(i, n)` and the sign a gradient along that axis takes there:
/// +1 in a direct copy of the terrain, -1 in a reflected one.
#[inline]
fn mirror_signed(i: i64, n: usize) -> (usize, f64) {
    let m = mirror(i, n);
    // Copies alternate direct / reflected every n cells, starting direct at
    // 0 (the terrain and its two neighbours without a division).
    let n_i = n as i64;
    let direct = if (0..n_i).contains(&i) {
        true
    } else if (-n_i..0).contains(&i) || (n_i..2 * n_i).contains(&i) {
        false
    } else {
        i.div_euclid(n_i).rem_euclid(2) == 0
    };
    (m, if direct { 1.0 } else { -1.0 })
}

/// Per cell, `[dh/dx, dh/dy]` by central differences one cell either side,
/// the neighbours beyond an edge being the mirrored cells.
fn cell_gradients(height_m: &[f32], rows: usize, cols: usize, res_m: f64) -> Vec<[f32; 2]> {
    let h = |i: i64, j: i64| f64::from(height_m[mirror(i, rows) * cols + mirror(j, cols)]);
    let per_2e = 0.5 / res_m;
    let mut out = Vec::with_capacity(rows * cols);
    for i in 0..rows as i64 {
        for j in 0..cols as i64 {
            out.push([
                ((h(i + 1, j) - h(i - 1, j)) * per_2e) as f32,
                ((h(i, j + 1) - h(i, j - 1)) * per_2e) as f32,
            ]);
        }
    }
    out
}

/// `(mirror(i, n), mirror(i + 1, n))`, without the reflections when both
/// are inside.
#[inline]
fn mirror_pair(i: i64, n: usize) -> (usize, usize) {
    if i >= 0 && i + 1 < n as i64 {
        (i as usize, i as usize + 1)
    } else {
        (mirror(i, n), mirror(i + 1, n))
    }
}

/// `x.floor() as i64` without the libm call (x86-64's baseline has no
/// rounding instruction): truncate, then step down for negative fractions.
/// Equal to `floor` for every finite `|x| < 2^63`; NaN gives 0 as the cast does.
#[inline]
fn floor_i64(x: f64) -> i64 {
    let i = x as i64;
    i - i64::from(x < i as f64)
}

/// A ray-surface hit.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Hit {
    /// Distance along the (unit) ray, m.
    pub t_m: f64,
    /// World point, m.
    pub point: [f64; 3],
}

impl<'a> Terrain<'a> {
    /// `world` ray cast through `accel` (which must be
    /// [`TerrainAccel::new`] of this world), with appearance salt `seed`.
    pub(crate) fn new(world: &'a World, accel: &'a TerrainAccel, seed: u64) -> Self {
        let g = &world.geometry;
        debug_assert_eq!(accel.gradient.len(), g.rows * g.cols);
        Terrain {
            world,
            rows: g.rows,
            cols: g.cols,
            res_m: g.resolution_m,
            per_res: 1.0 / g.resolution_m,
            origin_m: g.origin_m,
            levels: &accel.levels,
            gradient: &accel.gradient,
            max_height_m: accel.max_height_m,
            salt: seed,
            color_overlap: 0.0,
            looks: std::sync::Arc::new(Appearances::new([])),
        }
    }

    /// The same terrain with these class looks.
    pub(crate) fn with_looks(mut self, looks: std::sync::Arc<Appearances>) -> Self {
        self.looks = looks;
        self
    }

    /// Linear RGB albedo at `(x, y)` of class `code` seen with pixel
    /// footprint `footprint_m` ([`albedo`] with this terrain's looks).
    pub(crate) fn albedo_at(&self, code: u8, x_m: f64, y_m: f64, footprint_m: f64) -> [f64; 3] {
        albedo(
            &self.looks,
            code,
            x_m,
            y_m,
            footprint_m,
            self.salt,
            self.color_overlap,
        )
    }

    /// The same terrain with class colours overlapping by `overlap` (see
    /// [`albedo`]).
    pub(crate) fn with_color_overlap(mut self, overlap: f64) -> Self {
        self.color_overlap = overlap.clamp(0.0, 1.0);
        self
    }

    /// Height-field cell size, m.
    pub(crate) fn res_m(&self) -> f64 {
        self.res_m
    }

    /// Bilinear height at world `(x, y)`, m (up), mirrored outside the terrain.
    #[inline]
    pub(crate) fn height_m(&self, x_m: f64, y_m: f64) -> f64 {
        let fx = (x_m - self.origin_m[0]) * self.per_res - 0.5;
        let fy = (y_m - self.origin_m[1]) * self.per_res - 0.5;
        let (i0, j0) = (floor_i64(fx), floor_i64(fy));
        let (tx, ty) = (fx - i0 as f64, fy - j0 as f64);
        let (ia, ib) = mirror_pair(i0, self.rows);
        let (ja, jb) = mirror_pair(j0, self.cols);
        let h = |i: usize, j: usize| f64::from(self.world.height_m[i * self.cols + j]);
        (h(ia, ja) * (1.0 - ty) + h(ia, jb) * ty) * (1.0 - tx)
            + (h(ib, ja) * (1.0 - ty) + h(ib, jb) * ty) * tx
    }

    /// Upward surface normal at `(x, y)` in world coordinates (z down, so the
    /// returned normal has a negative z): [`normal_over`](Self::normal_over)
    /// one cell either side, from the cell gradients. Central differences of
    /// the bilinear surface one cell apart are the bilinear interpolation of
    /// the cells' central differences (the fractions are the same at `x - e`
    /// and `x + e`), so this is the same normal up to rounding; in a
    /// mirrored copy a gradient changes sign along each reflected axis.
    pub(crate) fn normal(&self, x_m: f64, y_m: f64) -> [f64; 3] {
        let fx = (x_m - self.origin_m[0]) * self.per_res - 0.5;
        let fy = (y_m - self.origin_m[1]) * self.per_res - 0.5;
        let (i0, j0) = (floor_i64(fx), floor_i64(fy));
        let (tx, ty) = (fx - i0 as f64, fy - j0 as f64);
        let ((ia, sa), (ib, sb)) = (
            mirror_signed(i0, self.rows),
            mirror_signed(i0 + 1, self.rows),
        );
        let ((ja, ta), (jb, tb)) = (
            mirror_signed(j0, self.cols),
            mirror_signed(j0 + 1, self.cols),
        );
        let g = |i: usize, j: usize| self.gradient[i * self.cols + j];
        let (g00, g01, g10, g11) = (g(ia, ja), g(ia, jb), g(ib, ja), g(ib, jb));
        let lerp2 = |a: f64, b: f64, c: f64, d: f64| {
            (a * (1.0 - ty) + b * ty) * (1.0 - tx) + (c * (1.0 - ty) + d * ty) * tx
        };
        let dhdx = lerp2(
            sa * f64::from(g00[0]),
            sa * f64::from(g01[0]),
            sb * f64::from(g10[0]),
            sb * f64::from(g11[0]),
        );
        let dhdy = lerp2(
            ta * f64::from(g00[1]),
            tb * f64::from(g01[1]),
            ta * f64::from(g10[1]),
            tb * f64::from(g11[1]),
        );
        let n = (dhdx * dhdx + dhdy * dhdy + 1.0).sqrt();
        [dhdx / n, dhdy / n, -1.0 / n]
    }

    /// The normal of the surface smoothed over a pixel footprint: central
    /// differences `half_baseline_m` (at least one cell) either side. Far
    /// away a pixel covers several sand ripples; sampling their slope at one
    /// point would alias into moiré, so the slope is averaged over the
    /// footprint instead (the geometric counterpart of the faded texture
    /// octaves in [`albedo`]).
    pub(crate) fn normal_over(&self, x_m: f64, y_m: f64, half_baseline_m: f64) -> [f64; 3] {
        let e = half_baseline_m.max(self.res_m);
        let dhdx = (self.height_m(x_m + e, y_m) - self.height_m(x_m - e, y_m)) / (2.0 * e);
        let dhdy = (self.height_m(x_m, y_m + e) - self.height_m(x_m, y_m - e)) / (2.0 * e);
        // Surface z = -h(x, y): normal pointing up (-z) is (dh/dx, dh/dy, -1)/|.|.
        let n = (dhdx * dhdx + dhdy * dhdy + 1.0).sqrt();
        [dhdx / n, dhdy / n, -1.0 / n]
    }

    /// Class code at `(x, y)` (nearest cell, mirrored outside the terrain).
    pub(crate) fn class_code(&self, x_m: f64, y_m: f64) -> u8 {
        let i = floor_i64((x_m - self.origin_m[0]) * self.per_res);
        let j = floor_i64((y_m - self.origin_m[1]) * self.per_res);
        self.world.class_codes[mirror(i, self.rows) * self.cols + mirror(j, self.cols)]
    }

    /// The mirrored height-cell index `(i, j)` of world `(x, y)`.
    #[inline]
    fn mirrored_cell(&self, x_m: f64, y_m: f64) -> (usize, usize) {
        let i = floor_i64((x_m - self.origin_m[0]) * self.per_res);
        let j = floor_i64((y_m - self.origin_m[1]) * self.per_res);
        (mirror(i, self.rows), mirror(j, self.cols))
    }

    /// First intersection of the ray `origin + t dir` (unit `dir`, world
    /// frame, z down) with the surface for `t` in `(t_min, t_max)`.
    pub(crate) fn intersect(
        &self,
        origin: [f64; 3],
        dir: [f64; 3],
        t_min: f64,
        t_max: f64,
    ) -> Option<Hit> {
        // Camera rays start in open air: try the coarsest level first.
        let (lo, hi, gap_lo, gap_hi) =
            self.bracket(origin, dir, t_min, t_max, self.levels.len() - 1)?;
        let t_hit = self.refine(origin, dir, (lo, gap_lo), hi, gap_hi);
        if t_hit >= t_max {
            return None;
        }
        Some(Hit {
            t_m: t_hit,
            point: [0, 1, 2].map(|k| origin[k] + t_hit * dir[k]),
        })
    }

    /// The crossing inside a bracket `(lo, hi)` of [`bracket`](Self::bracket)
    /// (`gap_hi` the gap at `hi`, the gap at `lo` when the march knew it): three Illinois (modified regula falsi)
    /// steps and a final secant. The gap is nearly linear over a bracket
    /// (at most a few cm), so this lands within micrometres of the crossing
    /// with four height samples, where bisection needed nine for 0.1 mm.
    fn refine(
        &self,
        origin: [f64; 3],
        dir: [f64; 3],
        (lo, gap_lo): (f64, Option<f64>),
        hi: f64,
        gap_hi: f64,
    ) -> f64 {
        let (mut a, mut b) = (lo, hi);
        let gap_lo = gap_lo.unwrap_or_else(|| self.gap_m(origin, dir, lo).0);
        let (mut ga, mut gb) = (gap_lo.max(0.0), gap_hi);
        let secant = |a: f64, b: f64, ga: f64, gb: f64| {
            let c = (a * gb - b * ga) / (gb - ga);
            // ga >= 0 > gb keeps c in [a, b]; guard rounding anyway.
            if c.is_finite() {
                c.clamp(a, b)
            } else {
                0.5 * (a + b)
            }
        };
        // Which end moved last (+1: a, -1: b), for the Illinois halving.
        let mut last = 0i8;
        for _ in 0..3 {
            let c = secant(a, b, ga, gb);
            let gc = self.gap_m(origin, dir, c).0;
            if gc < 0.0 {
                b = c;
                gb = gc;
                if last == -1 {
                    ga *= 0.5;
                }
                last = -1;
            } else {
                a = c;
                ga = gc;
                if last == 1 {
                    gb *= 0.5;
                }
                last = 1;
            }
        }
        secant(a, b, ga, gb)
    }

    /// Whether the ray meets the surface for `t` in `(t_min, t_max)`: the
    /// same answer as `intersect(..).is_some()`, without refining the hit
    /// (shadow rays only need the yes or no).
    pub(crate) fn occluded(&self, origin: [f64; 3], dir: [f64; 3], t_min: f64, t_max: f64) -> bool {
        // Shadow rays start on the surface: the finest level first.
        match self.bracket(origin, dir, t_min, t_max, 0) {
            None => false,
            // The crossing lies before `hi`, which is before `t_max`.
            Some((_, hi, _, _)) if hi < t_max => true,
            // The bracket straddles `t_max` (rare): refine as `intersect` does.
            Some(_) => self.intersect(origin, dir, t_min, t_max).is_some(),
        }
    }

    /// Height of the ray point at `t` above the surface, m, and the point.
    #[inline]
    fn gap_m(&self, origin: [f64; 3], dir: [f64; 3], t: f64) -> (f64, [f64; 3]) {
        let p = [
            origin[0] + t * dir[0],
            origin[1] + t * dir[1],
            origin[2] + t * dir[2],
        ];
        (-p[2] - self.height_m(p[0], p[1]), p)
    }

    /// March the ray to its first surface crossing: `(lo, hi, gap at lo if
    /// sampled, gap at hi)` with the ray above the surface at `lo` and below
    /// it at `hi`, or `None` when it
    /// leaves `(t_min, t_max)` (or starts below the surface). Far above the
    /// surface it skips empty space through the acceleration levels (it
    /// climbs one level after a skip and descends when a level's bound is
    /// too close); near the surface it marches in half-cell steps that grow
    /// with distance.
    fn bracket(
        &self,
        origin: [f64; 3],
        dir: [f64; 3],
        t_min: f64,
        t_max: f64,
        start_level: usize,
    ) -> Option<(f64, f64, Option<f64>, f64)> {
        let horizontal = (dir[0] * dir[0] + dir[1] * dir[1]).sqrt();
        // Per level, the ray distance that advances `cells - 2` cells
        // horizontally (no division inside the march).
        let mut level_step = [f64::INFINITY; MAX_LEVELS];
        if horizontal > 1e-9 {
            let per_horizontal = self.res_m / horizontal;
            for (step, lv) in level_step.iter_mut().zip(self.levels) {
                *step = (lv.cells as f64 - 2.0) * per_horizontal;
            }
        }
        let per_dz = if dir[2] > 0.0 { 1.0 / dir[2] } else { 0.0 };
        let fine_m = 0.5 * self.res_m;
        let mut t = t_min;
        // Starts below the surface (e.g. a shadow ray from a grazing hit)?
        // Only worth a height sample when the start is not above its block.
        let (i, j) = self.mirrored_cell(origin[0] + t * dir[0], origin[1] + t * dir[1]);
        if -(origin[2] + t * dir[2]) <= f64::from(self.levels[0].dilated_max(i, j))
            && self.gap_m(origin, dir, t).0 < 0.0
        {
            return None;
        }
        // The level to try first (climbs after a skip, descends on failure).
        let mut level = start_level.min(self.levels.len() - 1);
        // The gap at `t` when a fine step sampled it (refinement reuses it).
        let mut gap_t = None;
        'march: while t < t_max {
            let z_up = -(origin[2] + t * dir[2]);
            // Above everything and level or rising (z is down): no hit.
            if z_up > self.max_height_m + 1e-3 && dir[2] <= 0.0 {
                return None;
            }
            let (i, j) = self.mirrored_cell(origin[0] + t * dir[0], origin[1] + t * dir[1]);
            for l in (0..=level).rev() {
                let lv = &self.levels[l];
                let gap = z_up - f64::from(lv.dilated_max(i, j)) - 1e-4;
                let mut step = level_step[l];
                if dir[2] > 0.0 {
                    step = step.min(gap * per_dz);
                }
                if gap > 0.0 && step > fine_m {
                    t += step;
                    level = (l + 1).min(self.levels.len() - 1);
                    gap_t = None;
                    continue 'march;
                }
            }
            level = 0;
            // Fine march; far away the step grows with distance (a pixel's
            // footprint grows too, 3 mm per metre of range stays below it).
            let t_next = t + fine_m.max(FINE_STEP_PER_M * t);
            let gap_next = self.gap_m(origin, dir, t_next).0;
            if gap_next < 0.0 {
                return Some((t, t_next, gap_t, gap_next));
            }
            t = t_next;
            gap_t = Some(gap_next);
        }
        None
    }
}

/// One acceleration level: blocks of `cells` x `cells` height cells, each
/// holding the maximum height over itself and its 8 neighbours, so a ray
/// more than that above its block may advance `cells - 2` cells
/// horizontally without meeting the surface (mirroring is distance
/// non-increasing, so this holds outside the terrain too).
#[derive(Clone)]
struct Level {
    /// Cells per block side (a power of two).
    cells: usize,
    /// `log2(cells)`.
    shift: u32,
    /// Blocks along x.
    rows: usize,
    /// Blocks along y.
    cols: usize,
    /// Dilated block maxima, m (up).
    dilated_max_m: Vec<f32>,
}

impl Level {
    /// Dilated maximum of the block holding mirrored cell `(i, j)`, m (up).
    #[inline]
    fn dilated_max(&self, i: usize, j: usize) -> f32 {
        let bi = (i >> self.shift).min(self.rows - 1);
        let bj = (j >> self.shift).min(self.cols - 1);
        self.dilated_max_m[bi * self.cols + bj]
    }

    /// The level of `cells`-cell blocks (a power of two) over a `rows` x
    /// `cols` height field.
    fn new(height_m: &[f32], rows: usize, cols: usize, cells: usize) -> Self {
        debug_assert!(cells.is_power_of_two());
        let (block_rows, block_cols) = (rows.div_ceil(cells), cols.div_ceil(cells));
        let mut block = vec![f32::NEG_INFINITY; block_rows * block_cols];
        for i in 0..rows {
            for j in 0..cols {
                let b = (i / cells) * block_cols + j / cells;
                block[b] = block[b].max(height_m[i * cols + j]);
            }
        }
        let mut dilated_max_m = vec![f32::NEG_INFINITY; block.len()];
        for bi in 0..block_rows {
            for bj in 0..block_cols {
                let mut m = f32::NEG_INFINITY;
                for di in -1i64..=1 {
                    for dj in -1i64..=1 {
                        // Neighbours across the edge are mirror images: the edge block itself.
                        let ni = (bi as i64 + di).clamp(0, block_rows as i64 - 1) as usize;
                        let nj = (bj as i64 + dj).clamp(0, block_cols as i64 - 1) as usize;
                        m = m.max(block[ni * block_cols + nj]);
                    }
                }
                dilated_max_m[bi * block_cols + bj] = m;
            }
        }
        Level {
            cells,
            shift: cells.trailing_zeros(),
            rows: block_rows,
            cols: block_cols,
            dilated_max_m,
        }
    }
}

/// Deterministic hash of a lattice point to `[-1, 1]`.
fn hash2(ix: i64, iy: i64, salt: u64) -> f64 {
    let mut h = (ix as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (iy as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ salt.wrapping_mul(0x1656_67B1_9E37_79F9);
    h ^= h >> 33;
    h = h.wrapping_mul(0xFF51_AFD7_ED55_8CCD);
    h ^= h >> 33;
    h = h.wrapping_mul(0xC4CE_B9FE_1A85_EC53);
    h ^= h >> 33;
    (h >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// Smooth value noise in `[-1, 1]` with feature size `scale_m`.
fn vnoise(x_m: f64, y_m: f64, scale_m: f64, salt: u64) -> f64 {
    let (fx, fy) = (x_m / scale_m, y_m / scale_m);
    let (i, j) = (floor_i64(fx), floor_i64(fy));
    let (tx, ty) = (fx - i as f64, fy - j as f64);
    let (sx, sy) = (tx * tx * (3.0 - 2.0 * tx), ty * ty * (3.0 - 2.0 * ty));
    let a = hash2(i, j, salt);
    let b = hash2(i + 1, j, salt);
    let c = hash2(i, j + 1, salt);
    let d = hash2(i + 1, j + 1, salt);
    (a * (1.0 - sx) + b * sx) * (1.0 - sy) + (c * (1.0 - sx) + d * sx) * sy
}

/// Texture octave `scale_m` faded by the pixel footprint (level of detail).
fn octave(x: f64, y: f64, scale_m: f64, footprint_m: f64, salt: u64) -> f64 {
    let w = (1.0 - footprint_m / scale_m).clamp(0.0, 1.0);
    if w == 0.0 {
        0.0
    } else {
        w * vnoise(x, y, scale_m, salt)
    }
}

/// Per class code, the class's look (`[class.appearance]`); codes the
/// scenario has no class for look like [`ClassAppearance::default`].
#[derive(Debug, Clone)]
pub(crate) struct Appearances {
    by_code: Vec<ClassAppearance>,
}

impl Appearances {
    /// The looks of a scenario's classes.
    pub(crate) fn new(classes: impl IntoIterator<Item = (TerrainClass, ClassAppearance)>) -> Self {
        let mut by_code = vec![ClassAppearance::default(); 256];
        for (class, look) in classes {
            by_code[usize::from(class.code())] = look;
        }
        Appearances { by_code }
    }

    fn of(&self, code: u8) -> &ClassAppearance {
        &self.by_code[usize::from(code)]
    }
}

/// Linear RGB albedo of the surface at world `(x, y)` of class `code`;
/// `footprint_m` is the size of one pixel on the surface. `color_overlap`
/// (`cameras.appearance.color_overlap`, 0 = each class its own palette)
/// blends, in decimetre patches, up to that fraction of the tone of the
/// class's `overlap` (tan damp sand, gray weathered rock, sand between
/// grass blades in the built-ins) into each class.
pub(crate) fn albedo(
    looks: &Appearances,
    code: u8,
    x: f64,
    y: f64,
    footprint_m: f64,
    salt: u64,
    color_overlap: f64,
) -> [f64; 3] {
    let look = looks.of(code);
    let own = class_albedo(look, x, y, footprint_m, salt);
    let Some(overlap) = look.overlap.as_ref().filter(|_| color_overlap > 0.0) else {
        return own;
    };
    // Weight field in [0, 1]: smooth decimetre patches (0 over about half the area).
    let (scale, k) = (overlap.scale_m, overlap.seed);
    let patchy = {
        let v =
            0.65 * vnoise(x, y, scale, salt ^ k) + 0.35 * vnoise(x, y, scale * 0.3, salt ^ (k + 1));
        (1.6 * v).clamp(0.0, 1.0)
    };
    let mix = |a: [f64; 3], b: [f64; 3], w: f64| [0, 1, 2].map(|q| a[q] * (1.0 - w) + b[q] * w);
    let luma = |c: [f64; 3]| 0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2];
    match &overlap.toward {
        OverlapToward::Tint { color, luma_ref } => {
            let tint = color.map(|c| c * luma(own) / luma_ref);
            mix(own, tint, color_overlap * patchy)
        }
        OverlapToward::Gray => {
            let l = luma(own);
            mix(own, [l * 1.02, l, l * 0.95], color_overlap * patchy)
        }
        OverlapToward::Class {
            class,
            amount,
            scale_m,
            seed,
        } => {
            // The other class showing through (pixel-scale, faded far away).
            let other = class_albedo(looks.of(class.code()), x, y, footprint_m, salt);
            let w = 0.5 + 0.5 * octave(x, y, *scale_m, footprint_m, salt ^ seed);
            mix(own, other, color_overlap * amount * w * patchy)
        }
    }
}

/// A class's own palette and texture (no overlap).
fn class_albedo(look: &ClassAppearance, x: f64, y: f64, footprint_m: f64, salt: u64) -> [f64; 3] {
    let field = |o: &Octave| {
        if o.fade {
            octave(x, y, o.scale_m, footprint_m, salt.wrapping_add(o.seed))
        } else {
            vnoise(x, y, o.scale_m, salt ^ o.seed)
        }
    };
    let texture: f64 = look.octaves.iter().map(|o| o.strength * field(o)).sum();
    let mut v = 1.0 + texture;
    if let Some(s) = &look.speckle
        && octave(x, y, s.scale_m, footprint_m, salt.wrapping_add(s.seed)) > s.above
    {
        v *= s.factor;
    }
    let base = match &look.mix {
        None => look.color,
        Some(m) => {
            let w = 0.5 + 0.5 * vnoise(x, y, m.scale_m, salt ^ m.seed);
            [0, 1, 2].map(|k| look.color[k] * w + m.color[k] * (1.0 - w))
        }
    };
    if let Some(b) = &look.blades {
        let blade: f64 = b.octaves.iter().map(|o| field(o) * o.strength).sum();
        let gap_w = (1.0 - footprint_m / b.gap_scale_m).clamp(0.0, 1.0);
        let shade = if blade < b.below {
            1.0 - b.gap_darkness * gap_w
        } else {
            1.0 + b.highlight * blade
        };
        let avg = 1.0 - b.far_darkening * (1.0 - gap_w);
        v *= shade * avg;
    }
    base.map(|c| c * v)
}

/// An axis-aligned box in the rover body frame, m (for shadows and occlusion).
#[derive(Debug, Clone, Copy)]
pub(crate) struct BodyBox {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

impl BodyBox {
    /// The smallest box holding all of `boxes` (an empty box for none).
    pub(crate) fn union(boxes: &[BodyBox]) -> BodyBox {
        boxes.iter().fold(
            BodyBox {
                min: [f64::INFINITY; 3],
                max: [f64::NEG_INFINITY; 3],
            },
            |u, b| BodyBox {
                min: [0, 1, 2].map(|k| u.min[k].min(b.min[k])),
                max: [0, 1, 2].map(|k| u.max[k].max(b.max[k])),
            },
        )
    }
}

/// A ray direction prepared for many slab tests: per axis its inverse, or
/// `None` along an axis it (nearly) does not move on. Shadow rays share
/// the sun's direction, so the divisions happen once per frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SlabDir {
    inv: [Option<f64>; 3],
}

impl SlabDir {
    pub(crate) fn new(dir: [f64; 3]) -> Self {
        SlabDir {
            inv: dir.map(|d| (d.abs() >= 1e-12).then(|| 1.0 / d)),
        }
    }
}

/// Slab test: entry distance of a ray (in the box's frame) into the box.
pub(crate) fn ray_box(origin: [f64; 3], dir: &SlabDir, b: &BodyBox) -> Option<f64> {
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for (k, &inv) in dir.inv.iter().enumerate() {
        let Some(inv) = inv else {
            if origin[k] < b.min[k] || origin[k] > b.max[k] {
                return None;
            }
            continue;
        };
        let (a, c) = ((b.min[k] - origin[k]) * inv, (b.max[k] - origin[k]) * inv);
        t0 = t0.max(a.min(c));
        t1 = t1.min(a.max(c));
        if t0 > t1 {
            return None;
        }
    }
    Some(t0)
}

/// Lighting of one data set, in world coordinates.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Light {
    /// Unit vector towards the sun (world, z down: negative z).
    pub to_sun: [f64; 3],
    /// Sun irradiance (linear RGB) on a surface facing it.
    pub sun_rgb: [f64; 3],
    /// Sky irradiance (linear RGB) on flat ground.
    pub sky_rgb: [f64; 3],
    /// Sky radiance seen by the camera at the horizon and the zenith.
    pub sky_horizon_rgb: [f64; 3],
    /// Sky radiance at the zenith.
    pub sky_zenith_rgb: [f64; 3],
}

impl Light {
    /// From the scenario's lighting spec: flat ground receives total
    /// irradiance 1 (before exposure), a `direct_fraction` of it from the sun.
    pub(crate) fn from_spec(l: &super::LightingSpec) -> Self {
        let e = l.sun_elevation_deg.to_radians();
        let a = l.sun_azimuth_deg.to_radians();
        let to_sun = [e.cos() * a.cos(), e.cos() * a.sin(), -e.sin()];
        let df = l.direct_fraction;
        // Low sun is warmer; the sky is bluer under a clear sky.
        let warm = (1.0 - (e / 0.6).min(1.0)) * df;
        let sun_tint = [1.0 + 0.12 * warm, 1.0 - 0.02 * warm, 1.0 - 0.2 * warm];
        let sky_tint = [1.0 - 0.08 * df, 1.0, 1.0 + 0.15 * df];
        let sun_scale = df / e.sin().max(0.05);
        Light {
            to_sun,
            sun_rgb: sun_tint.map(|c| c * sun_scale),
            sky_rgb: sky_tint.map(|c| c * (1.0 - df).max(0.08)),
            sky_horizon_rgb: [0.85, 0.87, 0.9].map(|c| c * (1.0 + 0.4 * (1.0 - df))),
            sky_zenith_rgb: [0.85 - 0.45 * df, 0.87 - 0.3 * df, 0.9 - 0.05 * df].map(|c| c * 1.2),
        }
    }

    /// Sky radiance along a (world, z down) view direction.
    pub(crate) fn sky(&self, dir: [f64; 3]) -> [f64; 3] {
        let up = (-dir[2]).clamp(0.0, 1.0).sqrt();
        [0, 1, 2].map(|k| self.sky_horizon_rgb[k] * (1.0 - up) + self.sky_zenith_rgb[k] * up)
    }
}

/// Camera response: exposure, white balance, gamma, noise, quantization.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Response {
    /// Gain from linear radiance to linear sensor value.
    pub gain_rgb: [f64; 3],
    /// Display gamma (sRGB-like).
    pub gamma: f64,
    /// Sensor noise standard deviation, gray levels.
    pub noise_dn: f64,
    /// Vignetting: fractional darkening at the image corner.
    pub vignetting: f64,
}

impl Response {
    /// 8-bit value of a linear channel (noise added by the caller).
    pub(crate) fn encode(&self, linear: f64, k: usize, vignette: f64) -> f64 {
        let v = (linear * self.gain_rgb[k] * vignette).max(0.0);
        // Soft shoulder instead of a hard clip above 1.
        let v = if v > 0.8 {
            0.8 + 0.2 * (1.0 - (-(v - 0.8) / 0.2).exp())
        } else {
            v
        };
        // Single precision is plenty for a value quantized to 8 bits (its
        // relative error, 1e-7, is 3e-5 gray levels) and its `powf` costs
        // a third of the double one.
        255.0 * f64::from((v as f32).powf((1.0 / self.gamma) as f32))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    /// The one-cell normal from the cell gradients is the central-difference
    /// normal of the bilinear surface, inside the terrain and in its mirrored
    /// copies (where the gradient changes sign).
    #[test]
    fn cell_gradient_normal_matches_central_differences() -> crate::Result<()> {
        let world = World::generate(&Scenario::builtin("beach")?, 3);
        let accel = TerrainAccel::new(&world);
        let terrain = Terrain::new(&world, &accel, 3);
        let g = &world.geometry;
        let (len_x, len_y) = (
            g.rows as f64 * g.resolution_m,
            g.cols as f64 * g.resolution_m,
        );
        let mut worst = 0.0f64;
        for k in 0..4000u64 {
            // Spread over three copies along each axis: -1, 0 (the terrain), +1.
            let u = (hash2(k as i64, 1, 9) + 1.0) / 2.0;
            let v = (hash2(k as i64, 2, 9) + 1.0) / 2.0;
            let x = g.origin_m[0] - len_x + 3.0 * len_x * u;
            let y = g.origin_m[1] - len_y + 3.0 * len_y * v;
            let a = terrain.normal(x, y);
            let b = terrain.normal_over(x, y, g.resolution_m);
            for q in 0..3 {
                worst = worst.max((a[q] - b[q]).abs());
            }
        }
        assert!(worst < 1e-5, "largest normal component difference {worst}");
        Ok(())
    }

    #[test]
    fn mirrored_gradient_signs_alternate_per_copy() {
        assert_eq!(mirror_signed(3, 10), (3, 1.0));
        assert_eq!(mirror_signed(-1, 10), (0, -1.0));
        assert_eq!(mirror_signed(12, 10), (7, -1.0));
        assert_eq!(mirror_signed(21, 10), (1, 1.0));
        assert_eq!(mirror_signed(-11, 10), (9, 1.0));
    }

    #[test]
    fn slab_test_with_a_prepared_direction() {
        let b = BodyBox {
            min: [-1.0, -1.0, -1.0],
            max: [1.0, 1.0, 1.0],
        };
        let toward = SlabDir::new([1.0, 0.0, 0.0]);
        assert_eq!(ray_box([-3.0, 0.0, 0.0], &toward, &b), Some(2.0));
        assert_eq!(ray_box([-3.0, 2.0, 0.0], &toward, &b), None);
        assert_eq!(ray_box([3.0, 0.0, 0.0], &toward, &b), None);
        let u = BodyBox::union(&[
            b,
            BodyBox {
                min: [2.0; 3],
                max: [3.0; 3],
            },
        ]);
        assert_eq!((u.min, u.max), ([-1.0; 3], [3.0; 3]));
    }
}

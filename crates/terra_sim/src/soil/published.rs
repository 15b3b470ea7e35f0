//! Published soil values the built-in testbed soils are checked against
//! (issue 13, item 7: "testbed soils that sink like soil").
//!
//! The reference is the set of Bekker pressure-sinkage parameters in
//! Wong, J. Y., *Theory of Ground Vehicles*, 4th ed., Wiley 2008,
//! Table 2.3 ("Values of terrain values", also the 3rd ed. 2001 the thesis
//! cites in 4.2.3.2), grouped into the families the thesis's five testbed
//! terrains belong to (4.3.1). A family's *published static sinkage* at a
//! load is the range of the sinkages its parameter sets give under the
//! same wheel at the same load, computed with the estimator's Bekker model
//! ([`terra_mech::BekkerModel`]); slip-sinkage is bounded by Lyasko's
//! (2010) `z(i) / z(0) = (1 + i) / (1 - 0.5 i)`.
//!
//! The values were transcribed from Wong's table and compared with an
//! independent public transcription (a Bekker soil list in a Project
//! Chrono-style script, "from Theory of Ground Vehicles, Wong et al., 2008").
//! Two entries disagree there: Hanamoto's 32 % sandy loam cohesion
//! (5.86 here, 5.17 there) and WES lean clay 32 % n (0.5 here, 0.15 there).
//! Neither changes the check's outcome: cohesion barely moves the static
//! sinkage, and with n = 0.15 the clay family's deepest set would be the
//! 55 % clayey soil, still far above modeling clay's 1 mm.
//!
//! Test-only data: nothing here reaches the simulator or the estimators.

/// One row of Wong (2008), Table 2.3.
#[derive(Debug, Clone, Copy)]
pub(crate) struct WongSet {
    /// Terrain and source as printed.
    pub name: &'static str,
    /// Sinkage exponent n.
    pub n: f64,
    /// Cohesive modulus k_c, kN/m^(n+1).
    pub kc_kn: f64,
    /// Frictional modulus k_phi, kN/m^(n+2).
    pub kphi_kn: f64,
    /// Cohesion c, kPa.
    pub cohesion_kpa: f64,
    /// Angle of internal shearing resistance phi, degrees.
    pub phi_deg: f64,
}

const fn set(
    name: &'static str,
    n: f64,
    kc_kn: f64,
    kphi_kn: f64,
    cohesion_kpa: f64,
    phi_deg: f64,
) -> WongSet {
    WongSet {
        name,
        n,
        kc_kn,
        kphi_kn,
        cohesion_kpa,
        phi_deg,
    }
}

/// "Upland sandy loam 51 % (Wong)": in both the dry and the moist loam families.
const UPLAND_SANDY_LOAM: WongSet = set(
    "Upland sandy loam 51 % (Wong)",
    1.10,
    74.6,
    2080.0,
    3.3,
    33.7,
);
/// "Rubicon sandy loam 43 % (Wong)": in both the dry and the moist loam families.
const RUBICON_SANDY_LOAM: WongSet = set(
    "Rubicon sandy loam 43 % (Wong)",
    0.66,
    6.9,
    752.0,
    3.7,
    29.8,
);
/// "North Gower clayey loam 46 % (Wong)": in both the dry and the moist loam families.
const NORTH_GOWER_CLAYEY_LOAM: WongSet = set(
    "North Gower clayey loam 46 % (Wong)",
    0.73,
    41.6,
    2471.0,
    6.1,
    26.6,
);

/// Wong (2008) Table 2.3: dry sand (Land Locomotion Laboratory).
pub(crate) const DRY_SAND_LLL: WongSet = set("dry sand (LLL)", 1.1, 0.99, 1528.43, 1.04, 28.0);
/// Wong (2008) Table 2.3: LETE sand (Wong), a dense dry sand.
pub(crate) const LETE_SAND: WongSet = set("LETE sand (Wong)", 0.79, 102.0, 5301.0, 1.3, 31.1);

/// Dry sands: the family of the fine, nearly cohesionless orange sand and
/// of the dry bentonite ("the appearance of fine-grained sand", 4.3.1; no
/// published Bekker set for dry bentonite powder was found).
pub(crate) const DRY_SANDS: [WongSet; 2] = [DRY_SAND_LLL, LETE_SAND];

/// Loams at low to moderate moisture: the family of the dry topsoil
/// ("loamy black soil ... dry to the touch", 4.3.1).
pub(crate) const DRY_LOAMS: [WongSet; 6] = [
    set("sandy loam 15 % (LLL)", 0.7, 5.27, 1515.04, 1.72, 29.0),
    set(
        "sandy loam 11 % (Michigan)",
        0.9,
        52.53,
        1127.97,
        4.83,
        20.0,
    ),
    UPLAND_SANDY_LOAM,
    RUBICON_SANDY_LOAM,
    NORTH_GOWER_CLAYEY_LOAM,
    set("Grenville loam 24 % (Wong)", 1.01, 0.06, 5880.0, 3.1, 29.8),
];

/// Moist loams: the family of the wet topsoil.
pub(crate) const WET_LOAMS: [WongSet; 7] = [
    set("sandy loam 22 % (LLL)", 0.2, 2.56, 43.12, 1.38, 38.0),
    set("sandy loam 23 % (Michigan)", 0.4, 11.42, 808.96, 9.65, 35.0),
    set("sandy loam 26 % (Hanamoto)", 0.3, 2.79, 141.11, 13.79, 22.0),
    set("sandy loam 32 % (Hanamoto)", 0.5, 0.77, 51.91, 5.86, 11.0),
    UPLAND_SANDY_LOAM,
    RUBICON_SANDY_LOAM,
    NORTH_GOWER_CLAYEY_LOAM,
];

/// Clays: the family of the damp, highly cohesive modeling clay.
pub(crate) const CLAYS: [WongSet; 6] = [
    set(
        "clayey soil 38 % (Thailand)",
        0.5,
        13.19,
        692.15,
        4.14,
        13.0,
    ),
    set(
        "clayey soil 55 % (Thailand)",
        0.7,
        16.03,
        1262.53,
        2.07,
        10.0,
    ),
    set("heavy clay 25 % (WES)", 0.13, 12.70, 1555.95, 68.95, 34.0),
    set("heavy clay 40 % (WES)", 0.11, 1.84, 103.27, 20.69, 6.0),
    set("lean clay 22 % (WES)", 0.2, 16.43, 1724.69, 68.95, 20.0),
    set("lean clay 32 % (WES)", 0.5, 1.52, 119.61, 13.79, 11.0),
];

/// Real single-wheel measurements in loose dry granular soil: 14-50 mm
/// of sinkage at 20-27 N (CMU Robomechanics Lab, `robomechanics/3d-terramechanics`,
/// K10-mini wheels r = 58 mm, b = 50 mm, slipping runs; range as quoted in
/// issue 13). A 100 mm wheel sinks less than a 58 mm one at equal load, so
/// the upper end is a loose bound for the testbed wheel.
pub(crate) const MEASURED_LOOSE_GRANULAR_MM: (f64, f64) = (14.0, 50.0);
/// Load range of [`MEASURED_LOOSE_GRANULAR_MM`], N.
pub(crate) const MEASURED_LOOSE_GRANULAR_LOAD_N: (f64, f64) = (20.0, 27.0);

/// Lyasko (2010) slip-sinkage ratio z(i) / z(0) = (1 + i) / (1 - 0.5 i),
/// the published model the truth model's `slip_sinkage = 1` stands for.
pub(crate) fn lyasko_ratio(slip: f64) -> f64 {
    let i = slip.abs().min(1.0);
    (1.0 + i) / (1.0 - 0.5 * i)
}

//! Terrain classes.
//!
//! Two vocabularies meet in terralearn:
//!
//! * [`TerrainClass`] — what the terrain *is* (a material class a human would
//!   name: sand, rock, beach grass, ...). The simulator's truth and the
//!   supervised classifiers of Chapters 2 and 3 use it.
//! * [`TractionClass`] — what the terrain *does* to a wheel: classes A to E of
//!   Table 5-3, defined by the lower bound of net traction DP/W. The
//!   self-supervised learner of 5.2 uses it.

use serde::{Deserialize, Serialize};

/// A terrain material class. Serialized in scenario files and logs as the
/// snake_case name (`"beach_grass"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum TerrainClass {
    /// Beach sand (Wingaersheek Beach, App. B).
    Sand,
    /// Beach rock outcrops.
    Rock,
    /// Beach grass mats.
    BeachGrass,
    /// Mars-like bedrock.
    Bedrock,
    /// Mars-like rippled sand.
    RippledSand,
    /// Mars-like soft drift material (appears late in the `mars` scenario).
    Drift,
    /// Testbed: dry bentonite clay (4.3.1).
    Bentonite,
    /// Testbed: modeling clay (4.3.1).
    ModelingClay,
    /// Testbed: orange sand (4.3.1).
    OrangeSand,
    /// Testbed: dry topsoil (4.3.1).
    DryTopsoil,
    /// Testbed: wet topsoil (4.3.1).
    WetTopsoil,
}

impl TerrainClass {
    /// Every class, in a fixed order (the order of [`TerrainClass::code`]).
    pub const ALL: [TerrainClass; 11] = [
        TerrainClass::Sand,
        TerrainClass::Rock,
        TerrainClass::BeachGrass,
        TerrainClass::Bedrock,
        TerrainClass::RippledSand,
        TerrainClass::Drift,
        TerrainClass::Bentonite,
        TerrainClass::ModelingClay,
        TerrainClass::OrangeSand,
        TerrainClass::DryTopsoil,
        TerrainClass::WetTopsoil,
    ];

    /// A stable small integer code, used in class rasters (`u8` arrays) of
    /// log truth. Code 255 is reserved for "no class".
    pub fn code(self) -> u8 {
        // Invariant: ALL lists every variant exactly once.
        Self::ALL
            .iter()
            .position(|c| *c == self)
            .map_or(u8::MAX, |i| i as u8)
    }

    /// Inverse of [`TerrainClass::code`]; `None` for unknown codes.
    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.get(usize::from(code)).copied()
    }

    /// The snake_case name used in files.
    pub fn name(self) -> &'static str {
        match self {
            TerrainClass::Sand => "sand",
            TerrainClass::Rock => "rock",
            TerrainClass::BeachGrass => "beach_grass",
            TerrainClass::Bedrock => "bedrock",
            TerrainClass::RippledSand => "rippled_sand",
            TerrainClass::Drift => "drift",
            TerrainClass::Bentonite => "bentonite",
            TerrainClass::ModelingClay => "modeling_clay",
            TerrainClass::OrangeSand => "orange_sand",
            TerrainClass::DryTopsoil => "dry_topsoil",
            TerrainClass::WetTopsoil => "wet_topsoil",
        }
    }

    /// Parse a snake_case name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|c| c.name() == name)
    }
}

impl std::fmt::Display for TerrainClass {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Mechanical terrain class of Table 5-3, defined by the range of the lower
/// bound of net traction DP/W (dimensionless, drawbar pull over vertical load).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum TractionClass {
    /// DP/W lower bound in [0.5, ∞): easily traversed (rough rock).
    A,
    /// DP/W lower bound in [0.25, 0.5).
    B,
    /// DP/W lower bound in [0.1, 0.25).
    C,
    /// DP/W lower bound in [0, 0.1).
    D,
    /// DP/W lower bound in (-∞, 0): untraversable on any slope.
    E,
}

impl TractionClass {
    /// All classes from most to least traversable.
    pub const ALL: [TractionClass; 5] = [
        TractionClass::A,
        TractionClass::B,
        TractionClass::C,
        TractionClass::D,
        TractionClass::E,
    ];

    /// The class whose Table 5-3 range contains `dpw_lower_bound`.
    /// NaN maps to [`TractionClass::E`], the conservative choice.
    ///
    /// ```
    /// # use terra_core::TractionClass;
    /// assert_eq!(TractionClass::from_dpw_lower_bound(0.5), TractionClass::A);
    /// assert_eq!(TractionClass::from_dpw_lower_bound(0.0), TractionClass::D);
    /// assert_eq!(TractionClass::from_dpw_lower_bound(-0.2), TractionClass::E);
    /// ```
    pub fn from_dpw_lower_bound(dpw_lower_bound: f64) -> Self {
        Self::ALL
            .iter()
            .copied()
            .find(|c| dpw_lower_bound >= c.dpw_lower_bound_range().0)
            .unwrap_or(TractionClass::E)
    }

    /// `(min, max)` of the DP/W lower bound for this class (Table 5-3).
    pub fn dpw_lower_bound_range(self) -> (f64, f64) {
        match self {
            TractionClass::A => (0.5, f64::INFINITY),
            TractionClass::B => (0.25, 0.5),
            TractionClass::C => (0.1, 0.25),
            TractionClass::D => (0.0, 0.1),
            TractionClass::E => (f64::NEG_INFINITY, 0.0),
        }
    }

    /// Index 0..5 (A = 0).
    pub fn index(self) -> usize {
        self as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_round_trip() {
        for c in TerrainClass::ALL {
            assert_eq!(TerrainClass::from_code(c.code()), Some(c));
            assert_eq!(TerrainClass::from_name(c.name()), Some(c));
        }
        assert_eq!(TerrainClass::from_code(200), None);
    }

    #[test]
    fn table_5_3_ranges_are_contiguous() {
        for w in TractionClass::ALL.windows(2) {
            assert_eq!(
                w[0].dpw_lower_bound_range().0,
                w[1].dpw_lower_bound_range().1
            );
        }
        assert_eq!(
            TractionClass::from_dpw_lower_bound(f64::NAN),
            TractionClass::E
        );
        assert_eq!(
            TractionClass::from_dpw_lower_bound(0.2499),
            TractionClass::C
        );
    }
}

//! What every experiment is: an [`Experiment`] (name, what it
//! regenerates, a config with `Default` and `tiny()`, run, report), and the
//! list of them ([`ALL`]) that `terralearn experiment NAME|all` runs.

use terra_report::output::OutputDir;

use crate::Result;

/// Command-line changes to an experiment's config.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Overrides {
    /// Distance of each traverse, m (experiments without traverses ignore it).
    pub distance_m: Option<f64>,
    /// Seed of the first traverse (or of the only one).
    pub seed: Option<u64>,
    /// Draw progress bars.
    pub show_progress: bool,
    /// `cameras.range` of the Chapter 3 data sets (visual classifier,
    /// novelty); other experiments ignore it.
    pub stereo_range: Option<terra_sim::RangeSource>,
}

impl Overrides {
    /// Set `distance_m` to the distance given, if one was; whether it was.
    pub fn set_distance(&self, distance_m: &mut f64) -> bool {
        self.distance_m.map(|d| *distance_m = d).is_some()
    }

    /// Set `seed` to the seed given, if one was.
    pub fn set_seed(&self, seed: &mut u64) {
        if let Some(s) = self.seed {
            *seed = s;
        }
    }

    /// Apply the distance, the first seed and the stereo range to the
    /// Chapter 3 / 5.1 data sets (`data`, and the config's `first_seed`).
    pub fn apply_to_data_sets(
        &self,
        data: &mut crate::visual_data::DataSetConfig,
        first_seed: &mut u64,
    ) {
        self.set_distance(&mut data.distance_m);
        if let Some(r) = self.stereo_range {
            data.stereo_range = r;
        }
        self.set_seed(first_seed);
    }
}

/// One thesis result regenerated on simulated data.
pub trait Experiment {
    /// Settings; `Default` is the thesis-sized run.
    type Config: Default;
    /// Everything it computed (written as JSON).
    type Report;
    /// Name on the command line and of the output folder.
    const NAME: &'static str;
    /// The thesis tables and figures it regenerates.
    const REGENERATES: &'static str;

    /// Tiny data sets: seconds instead of minutes, for smoke tests.
    fn tiny() -> Self::Config;
    /// Apply command-line overrides.
    fn apply(config: &mut Self::Config, overrides: &Overrides);
    /// Run it, writing JSON, markdown and figures into `out`.
    ///
    /// # Errors
    /// A bad configuration, failed simulation or unwritable output.
    fn run(config: &Self::Config, out: &mut OutputDir) -> Result<Self::Report>;
    /// The markdown report (ours beside the thesis's).
    fn markdown(report: &Self::Report) -> String;
}

/// An experiment of [`ALL`], type-erased for the command line.
#[derive(Debug, Clone, Copy)]
pub struct Entry {
    /// [`Experiment::NAME`].
    pub name: &'static str,
    /// [`Experiment::REGENERATES`].
    pub regenerates: &'static str,
    run: fn(bool, &Overrides, &mut OutputDir) -> Result<String>,
}

impl Entry {
    /// The entry of experiment `E`.
    pub const fn of<E: Experiment>() -> Self {
        Entry {
            name: E::NAME,
            regenerates: E::REGENERATES,
            run: run_markdown::<E>,
        }
    }

    /// Run with the default (or, with `tiny`, the tiny) config changed by
    /// `overrides`; returns the markdown report.
    ///
    /// # Errors
    /// What the experiment returns.
    pub fn run(&self, tiny: bool, overrides: &Overrides, out: &mut OutputDir) -> Result<String> {
        (self.run)(tiny, overrides, out)
    }
}

fn run_markdown<E: Experiment>(
    tiny: bool,
    overrides: &Overrides,
    out: &mut OutputDir,
) -> Result<String> {
    let mut config = if tiny {
        E::tiny()
    } else {
        E::Config::default()
    };
    E::apply(&mut config, overrides);
    let report = E::run(&config, out)?;
    Ok(E::markdown(&report))
}

/// Every experiment, in the order `experiment all` runs them.
pub const ALL: [Entry; 8] = [
    Entry::of::<crate::vibration::Vibration>(),
    Entry::of::<crate::torque::TorqueClustering>(),
    Entry::of::<crate::mech::testbed::MechTestbed>(),
    Entry::of::<crate::mech::beach::MechBeach>(),
    Entry::of::<crate::visual_classifier::VisualClassifierExperiment>(),
    Entry::of::<crate::novelty::Novelty>(),
    Entry::of::<crate::self_supervised::SelfSupervised>(),
    Entry::of::<crate::learning_system::LearningSystem>(),
];

/// The experiment called `name`.
pub fn find(name: &str) -> Option<&'static Entry> {
    ALL.iter().find(|e| e.name == name)
}

/// Implements [`Experiment`] for a unit type over a module's `NAME`,
/// config (`Default` + `tiny()`), `run` and `markdown`.
macro_rules! experiment {
    ($(#[$doc:meta])* $ty:ident($config:ty => $report:ty), $regenerates:expr, |$c:ident, $o:ident| $apply:block) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
        pub struct $ty;

        impl $crate::experiment::Experiment for $ty {
            type Config = $config;
            type Report = $report;
            const NAME: &'static str = NAME;
            const REGENERATES: &'static str = $regenerates;

            fn tiny() -> $config {
                <$config>::tiny()
            }

            fn apply($c: &mut $config, $o: &$crate::experiment::Overrides) {
                $c.show_progress = $o.show_progress;
                $apply
            }

            fn run(config: &$config, out: &mut OutputDir) -> $crate::Result<$report> {
                run(config, out)
            }

            fn markdown(report: &$report) -> String {
                markdown(report)
            }
        }
    };
}
pub(crate) use experiment;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_data_set_experiment_takes_the_stereo_range_and_seed() {
        use terra_sim::RangeSource;
        let o = Overrides {
            distance_m: Some(3.0),
            seed: Some(77),
            show_progress: false,
            stereo_range: Some(RangeSource::Model),
        };
        let mut c = crate::self_supervised::SelfSupervisedConfig::default();
        <crate::self_supervised::SelfSupervised as Experiment>::apply(&mut c, &o);
        assert_eq!(
            (c.data.stereo_range, c.data.distance_m, c.first_seed),
            (RangeSource::Model, 3.0, 77)
        );
        let mut c = crate::novelty::NoveltyConfig::default();
        <crate::novelty::Novelty as Experiment>::apply(&mut c, &o);
        assert_eq!(
            (c.data.stereo_range, c.first_seed),
            (RangeSource::Model, 77)
        );
        let mut c = crate::visual_classifier::VisualClassifierConfig::default();
        <crate::visual_classifier::VisualClassifierExperiment as Experiment>::apply(&mut c, &o);
        assert_eq!(
            (c.data.stereo_range, c.first_seed),
            (RangeSource::Model, 77)
        );
    }

    #[test]
    fn traverse_experiments_take_the_distance_and_seed_and_keep_them_when_none_is_given() {
        let o = Overrides {
            distance_m: Some(3.0),
            seed: Some(9),
            ..Overrides::default()
        };
        let mut c = crate::vibration::VibrationConfig::default();
        <crate::vibration::Vibration as Experiment>::apply(&mut c, &o);
        assert_eq!((c.distance_m, c.first_seed), (3.0, 9));
        assert!(c.tuning_distance_m <= 3.0);
        let mut c = crate::mech::beach::MechBeachConfig::default();
        <crate::mech::beach::MechBeach as Experiment>::apply(&mut c, &o);
        assert_eq!((c.distance_m, c.first_seed), (Some(3.0), 9));
        let mut c = crate::learning_system::LearningSystemConfig::default();
        <crate::learning_system::LearningSystem as Experiment>::apply(&mut c, &o);
        assert_eq!((c.distance_m, c.seed), (3.0, 9));
        let mut c = crate::mech::testbed::MechTestbedConfig::default();
        <crate::mech::testbed::MechTestbed as Experiment>::apply(&mut c, &o);
        assert_eq!(c.seed, 9);
        let before = crate::torque::TorqueConfig::default();
        let mut c = before.clone();
        <crate::torque::TorqueClustering as Experiment>::apply(&mut c, &Overrides::default());
        assert_eq!(c, before);
    }

    #[test]
    fn names_are_unique_and_found() {
        for e in &ALL {
            assert_eq!(find(e.name).map(|f| f.name), Some(e.name));
            assert_eq!(ALL.iter().filter(|o| o.name == e.name).count(), 1);
            assert!(!e.regenerates.is_empty());
        }
        assert!(find("no-such-experiment").is_none());
    }
}

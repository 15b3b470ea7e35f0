//! One module per subcommand.

pub mod experiment;
pub mod features;
pub mod import;
pub mod log;
pub mod mech;
pub mod run;
pub mod simulate;
pub mod stereo;
pub mod svm;
pub mod view;

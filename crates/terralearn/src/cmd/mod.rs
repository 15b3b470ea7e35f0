//! One module per subcommand.

pub mod features;
pub mod log;
pub mod simulate;
pub mod svm;

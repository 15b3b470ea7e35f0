//! One module per subcommand.

pub mod log;
pub mod simulate;
pub mod svm;

//! The terrain learning system for novel environments (thesis 5.2) run end
//! to end on a simulated traverse or a recorded log: the engine behind
//! `terralearn run` and `terralearn experiment learning-system`
//! (Figs. 5-12 to 5-14).

pub mod folder;
pub mod source;

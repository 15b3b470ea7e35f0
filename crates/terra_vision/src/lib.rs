//! `terra_vision` — see ARCHITECTURE.md. Not built yet.

pub mod camera;

//! `terra_mech` — see ARCHITECTURE.md. Not built yet.

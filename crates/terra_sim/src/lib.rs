//! `terra_sim` — see ARCHITECTURE.md. Not built yet.

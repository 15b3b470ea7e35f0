//! `terra_learn` — see ARCHITECTURE.md. Not built yet.

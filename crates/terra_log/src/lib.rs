//! `terra_log` — see ARCHITECTURE.md. Not built yet.

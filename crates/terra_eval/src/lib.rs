//! `terra_eval` — see ARCHITECTURE.md. Not built yet.

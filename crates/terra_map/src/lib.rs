//! `terra_map` — see ARCHITECTURE.md. Not built yet.

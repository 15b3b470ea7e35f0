//! `terra_system` — see ARCHITECTURE.md. Not built yet.

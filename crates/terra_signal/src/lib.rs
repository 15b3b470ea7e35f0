//! `terra_signal` — see ARCHITECTURE.md. Not built yet.

//! Python bindings (filled in by the foundation issue).

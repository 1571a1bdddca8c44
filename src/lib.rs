//! prism

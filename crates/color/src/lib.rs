//! prism-color

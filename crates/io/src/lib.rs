//! prism-io

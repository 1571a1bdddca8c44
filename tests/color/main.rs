//! prism-color: the embedded CIE 1931 data against the CIE's files, reference conversions,
//! exhaustive 8-bit round trips, the value parser, the diagrams, and bulk plane conversions
//! (sequential and parallel give the same bits).

mod bulk;
mod parse_and_raster;
mod pipeline;
mod reference;

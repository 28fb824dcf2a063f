//! What a render is for, beyond luminance: the natural sky, colour (lamp spectra through the
//! spectral atmosphere), the observers' indicators and the report.

pub mod colour;
pub mod colour_tables;
pub mod indicators;
pub mod natural;
pub mod report;

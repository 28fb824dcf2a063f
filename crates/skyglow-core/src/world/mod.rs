//! The real world: city files (CSV, GeoJSON, gzip), the bundled GeoNames dataset of the world's
//! cities, and the built-in observatory sites, each turned into a scene's cities.

pub mod cities_file;
pub mod cities_spec;
pub mod dataset;
pub mod sites;

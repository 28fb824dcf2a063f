//! The `fast` method's tables and fields for the GPU: what `skyglow_core::fast::sky::FastSky` built
//! on the CPU (one definition: the GPU never builds a table), flattened into one buffer of 32-bit
//! words that the shaders read (`shaders/fast_tables.wgsl`) with the CPU's warps, Catmull-Rom
//! weights and fallbacks.
//!
//! The buffer: a directory per city slot (its table's header, or [`NO_TABLE`]), each slot's
//! first item, the slots with a table in the order the faint band evaluates them (largest bound
//! first, as `FastSky::luminance` sorts them), a directory of fields, the fields' members, then
//! the headers (words named by [`table_word`] and [`field_word`]) and the values: each table's
//! ln(b + floor) as the CPU stores it (f32), each field's rows and its kernel's rings as f32.
//! Integers are stored as themselves, reals as their f32 bits.
//!
//! One binding holds it all, so it must fit the adapter's `max_storage_buffer_binding_size`
//! (128 MiB on lavapipe): [`TablesUpload::new`] refuses a larger one with
//! [`GpuError::BufferTooLarge`]. A scene's tables take about 4 KB a city and its fields up to a
//! few MB each (a field row has at most 65,536 samples), so only scenes of tens of thousands of
//! towns outside any field come near it.

use crate::error::GpuError;
use crate::layout::{GpuCity, GpuMethod, UnsupportedMethod};
use skyglow_core::Sky;
use skyglow_core::fast::field::TownFieldData;
use skyglow_core::fast::sky::FastSky;
use skyglow_core::fast::tables::CityTableData;

pub use crate::layout::{
    BAND_BISECTIONS, MEMBER_WORDS, NO_TABLE, field_word, item_status, table_word,
};

/// A scene's tables and fields as the GPU reads them.
#[derive(Debug, Clone)]
pub struct TablesUpload {
    /// The city slots of the render: the simulated cities outside any field, in scene order,
    /// then each field's unit city (its template; not an item of any pixel).
    pub cities: Vec<GpuCity>,
    /// How many of `cities` are items of each pixel (the rest are the templates).
    pub item_cities: u32,
    /// The words.
    pub words: Vec<u32>,
    /// Where the parts start, and their counts (see [`crate::layout::GpuTablesParams`]).
    pub table_directory: u32,
    /// Word offset of each slot's first item.
    pub item_first: u32,
    /// Word offset of the faint order.
    pub faint_order: u32,
    /// Slots in the faint order.
    pub faint_count: u32,
    /// Word offset of the field directory.
    pub field_directory: u32,
    /// Fields.
    pub field_count: u32,
    /// Word offset of the members.
    pub members: u32,
    /// Members of the fields whose horizon band sums each town.
    pub member_count: u32,
    /// The direct rule the tables fall back to.
    pub method: GpuMethod,
    /// FAINT_SHARE × the tables' tolerance (core: `FastSky::luminance`).
    pub share: f32,
}

fn f(v: f64) -> u32 {
    (v as f32).to_bits()
}

impl TablesUpload {
    /// `fast`'s tables and fields of `sky` in the GPU's words, or why they cannot go to the GPU
    /// (a binding over `limit` bytes, a method setting the GPU lacks).
    pub fn new(sky: &Sky, fast: &FastSky, limit: u64) -> Result<TablesUpload, GpuError> {
        let method = GpuMethod::new(fast.direct_method())?;
        let tables = fast.tables();
        let fields = fast.fields();
        let mut in_field = vec![false; sky.cities.len()];
        fields
            .iter()
            .flat_map(|f| &f.members)
            .for_each(|&i| in_field[i] = true);
        let slots: Vec<usize> = (0..sky.cities.len())
            .filter(|&i| sky.simulated[i] && !in_field[i])
            .collect();
        let mut cities: Vec<GpuCity> = slots.iter().map(|&i| (&sky.cities[i]).into()).collect();
        let item_cities = cities.len() as u32;
        let exported: Vec<TownFieldData> = fields.iter().map(|f| f.export()).collect();
        cities.extend(exported.iter().map(|f| GpuCity::from(f.template)));
        let n = slots.len() as u32;
        // The members are the towns the horizon band sums one by one.
        let band_sources = |f: &TownFieldData| if f.band_by_rows { 0 } else { f.sources.len() };
        let member_count: usize = exported.iter().map(band_sources).sum();
        // The fixed parts first, the headers and values after them.
        let table_directory = 0;
        let item_first = table_directory + n;
        let faint_order = item_first + n;
        let field_directory = faint_order + n;
        let members = field_directory + exported.len() as u32;
        let mut words = vec![0u32; (members as usize) + MEMBER_WORDS as usize * member_count];
        let mut first_item = 0u32;
        let mut order: Vec<(usize, f64)> = Vec::new();
        for (s, &i) in slots.iter().enumerate() {
            words[(item_first + s as u32) as usize] = first_item;
            first_item += crate::twin::city_item_count(&cities[s], &method);
            words[(table_directory + s as u32) as usize] = match &tables[i] {
                Some(t) => {
                    order.push((s, t.faint_bound()));
                    let header = words.len() as u32;
                    push_table(&mut words, &t.export());
                    header
                }
                None => NO_TABLE,
            };
        }
        // Largest bound first, ties in scene order (FastSky::luminance's stable sort).
        order.sort_by(|a, b| b.1.total_cmp(&a.1));
        for (k, &(s, _)) in order.iter().enumerate() {
            words[(faint_order + k as u32) as usize] = s as u32;
        }
        let mut member = members as usize;
        for (k, field) in exported.iter().enumerate() {
            let header = words.len() as u32;
            words[(field_directory + k as u32) as usize] = header;
            push_field(&mut words, field, item_cities + k as u32);
            for &(scale, azimuth, distance) in &field.sources[..band_sources(field)] {
                words[member..member + 4].copy_from_slice(
                    &[f(scale), f(azimuth), f(distance)]
                        .into_iter()
                        .chain([k as u32])
                        .collect::<Vec<_>>(),
                );
                member += MEMBER_WORDS as usize;
            }
        }
        let bytes = 4 * words.len() as u64;
        if bytes > limit {
            return Err(GpuError::BufferTooLarge {
                what: format!(
                    "the fast method's {} tables and {} fields",
                    order.len(),
                    exported.len()
                ),
                bytes,
                limit,
            });
        }
        if member_count > u32::MAX as usize / 64 {
            return Err(
                UnsupportedMethod::Setting(format!("{member_count} towns in fields")).into(),
            );
        }
        Ok(TablesUpload {
            cities,
            item_cities,
            words,
            table_directory,
            item_first,
            faint_order,
            faint_count: order.len() as u32,
            field_directory,
            field_count: exported.len() as u32,
            members,
            member_count: member_count as u32,
            method,
            share: (fast.faint_share() * fast.tolerance()) as f32,
        })
    }
}

/// Append a table's header and values.
fn push_table(words: &mut Vec<u32>, t: &CityTableData) {
    let start = words.len();
    words.resize(start + table_word::LEN as usize, 0);
    let h = &mut words[start..];
    use table_word as tw;
    let (low_top, low_beta) = t.low_band.unwrap_or((-1.0, 0.0));
    for (word, value) in [
        (tw::AZIMUTH, f(t.azimuth_rad)),
        (tw::COLUMNS, t.columns as u32),
        (tw::ROWS, t.rows as u32),
        (tw::STEP_BETA, f(t.step_beta)),
        (tw::STEP_ELEVATION, f(t.step_elevation)),
        (tw::WARP_FINE, f(t.warp.fine_rad)),
        (tw::WARP_COARSE, f(t.warp.coarse_rad)),
        (tw::ELEVATION_WARP_FINE, f(t.elevation_warp.fine_rad)),
        (tw::ELEVATION_WARP_COARSE, f(t.elevation_warp.coarse_rad)),
        (tw::EDGE_TAN_CHI, f(t.edge_tan_chi.unwrap_or(-1.0))),
        (tw::FIRST_ELEVATION, f(t.first_elevation)),
        (tw::LOW_TOP, f(low_top)),
        (tw::LOW_BETA, f(low_beta)),
        (tw::FLOOR, f(t.floor)),
        (tw::OPEN_PEAK, f(t.open_peak)),
        (tw::DIRECTION, f(t.city_direction[0])),
        (tw::DIRECTION + 1, f(t.city_direction[1])),
        (tw::DIRECTION + 2, f(t.city_direction[2])),
        (tw::COS_DIRECT, f(t.cos_direct_radius)),
        (tw::BYPASS, u32::from(t.bypass)),
        (tw::FAINT_BOUND, f(t.faint_bound)),
        (tw::VALUES, (start + tw::LEN as usize) as u32),
    ] {
        h[word as usize] = value;
    }
    words.extend(t.values.iter().map(|v| v.to_bits()));
}

/// Append a field's header, its row and ring tables and their values.
fn push_field(words: &mut Vec<u32>, field: &TownFieldData, template: u32) {
    use field_word as fw;
    let start = words.len();
    words.resize(start + fw::LEN as usize, 0);
    let k = &field.kernel;
    let row_table = words.len();
    words.resize(row_table + 2 * field.rows.len(), 0);
    let ring_table = words.len();
    let stride = fw::RING_WORDS as usize;
    words.resize(ring_table + stride * k.rings.len(), 0);
    for (r, samples) in field.rows.iter().enumerate() {
        words[row_table + 2 * r] = words.len() as u32;
        words[row_table + 2 * r + 1] = samples.len() as u32;
        words.extend(samples.iter().map(|&v| f(v)));
    }
    for (r, ring) in k.rings.iter().enumerate() {
        let entry = ring_table + stride * r;
        words[entry] = f(ring.distance_km);
        words[entry + 1] = f(ring.floor);
        words[entry + 2] = words.len() as u32;
        words.extend(ring.values.iter().map(|&v| f(v)));
        words[entry + 3] = words.len() as u32;
        words.extend(ring.edges.iter().map(|&v| f(v)));
    }
    for (word, value) in [
        (fw::ROWS, field.rows.len() as u32),
        (fw::FLOOR, f(field.floor)),
        (fw::BAND_SPREAD_FACTOR, f(field.band_spread_factor)),
        (fw::BAND_NOISE, f(field.band_noise)),
        (fw::BAND_SHARE, f(field.band_share)),
        (fw::ROW_TABLE, row_table as u32),
        (fw::LN_DISTANCE0, f(k.ln_distance0)),
        (fw::RING_STEP, f(k.ring_step)),
        (fw::RING_COUNT, k.rings.len() as u32),
        (fw::KERNEL_COLUMNS, k.columns as u32),
        (fw::STEP_ELEVATION, f(k.step_elevation)),
        (fw::STEP_AZIMUTH, f(k.step_azimuth)),
        (fw::ELEVATION_WARP_FINE, f(k.elevation_warp.fine_rad)),
        (fw::ELEVATION_WARP_COARSE, f(k.elevation_warp.coarse_rad)),
        (fw::AZIMUTH_WARP_FINE, f(k.azimuth_warp.fine_rad)),
        (fw::AZIMUTH_WARP_COARSE, f(k.azimuth_warp.coarse_rad)),
        (fw::RING_TABLE, ring_table as u32),
        (fw::TEMPLATE, template),
        (fw::BAND_FLOOR, f(field.band_floor)),
        (fw::BAND_BY_ROWS, u32::from(field.band_by_rows)),
        (fw::KERNEL_ROWS, k.rows as u32),
        (fw::ROW_FACTOR, field.row_factor as u32),
    ] {
        words[start + word as usize] = value;
    }
}

//! No panic on any city file: mutated valid files (names in many scripts, numbers at the edges of
//! their ranges), files cut anywhere (gzip streams too), wrong encodings, huge fields and a
//! million rows, through `read_csv` (plain and gzip), `read_geojson` and the file entry
//! `read_cities_file`. Each read gives finite, sane cities (exactly the generated ones where the
//! file was not damaged) or an error naming the file, at a line where the problem has one. CI runs
//! `SKYGLOW_FUZZ_CASES` (10,000 by default) cases of each fuzzer; docs/fuzzing.md has the commands
//! and the measurements.

mod fuzzing;

use fuzzing::{fuzz_cases, run_on_every_core};
use proptest::prelude::*;
use proptest::test_runner::{TestCaseError, TestCaseResult};
use skyglow_core::scene::{City, CityOutput, CityPosition};
use skyglow_core::world::cities_file::{RadiusLaw, read_cities_file, read_csv, read_geojson};
use skyglow_core::{Scene, SceneError};
use skyglow_model::geo::GeoPoint;
use std::io::{Read, Write};

/// The names in-memory files are read under; every error must name its file.
const CSV_FILE: &str = "fuzz-towns.csv";
const GEOJSON_FILE: &str = "fuzz-towns.geojson";

/// The longest key and message of one problem: a message quotes a bad cell, not 10 MB of it.
const MAX_PROBLEM_BYTES: usize = 1024;

fn all(_: GeoPoint) -> bool {
    true
}

/// Names in many scripts, and the characters that break naive CSV and JSON writers.
static NAMES: [&str; 34] = [
    "Tucson",
    "São Paulo",
    "Zürich",
    "Łódź",
    "Reykjavík",
    "Москва",
    "Αθήνα",
    "القاهرة",
    "ירושלים",
    "मुंबई",
    "কলকাতা",
    "東京",
    "北京市",
    "서울",
    "กรุงเทพมหานคร",
    "ᐃᖃᓗᐃᑦ",
    "ᏣᎳᎩ",
    "አዲስ አበባ",
    "თბილისი",
    "Երևան",
    "𐌰𐌹𐌽𐍃",
    "🏙️ Metro",
    "e\u{301}cole",
    "Zwi\u{200d}schen",
    "\u{202e}lirpA",
    "St. John's",
    "Washington, D.C.",
    "\"Quoted\" Town",
    "two\nlines",
    "cr\rinside",
    "tab\tinside",
    "  padded  ",
    "NUL\u{0}inside",
    "x",
];

/// Edges of each range (and values near them) that a file may hold.
static LATITUDES: [f64; 8] = [
    -90.0,
    90.0,
    0.0,
    -0.0,
    1e-300,
    -5e-324,
    89.999_999_999_999_99,
    45.0,
];
static LONGITUDES: [f64; 7] = [
    -180.0,
    0.0,
    -0.0,
    180.0,
    359.999_999_999_999_94,
    359.9,
    -179.999_999_999_999_97,
];
static POPULATIONS: [f64; 6] = [0.0, 1e10, 1.0, 0.5, 9_999_999_999.999_998, 5e-324];
static RADII: [f64; 4] = [0.0, 500.0, 1e-9, 499.999_999_999_999_94];
static ALTITUDES: [f64; 4] = [-0.5, 6.0, 0.0, -0.0];
static LUMENS: [f64; 3] = [0.0, 1e6, 1000.0];

/// Cells that break naive number parsers and range checks.
static BAD_CELLS: [&str; 40] = [
    "",
    " ",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "infinity",
    "1e400",
    "-1e400",
    "1e-400",
    "-0",
    "0x10",
    "1_000",
    "1,5",
    "１２",
    "٣",
    "½",
    "1e",
    "e5",
    ".",
    "-",
    "+",
    "--1",
    "9999999999999999999999",
    "\u{0}",
    "\"",
    "\u{feff}5",
    "91",
    "-91",
    "360",
    "-180.0000001",
    "1e10",
    "10000000001",
    "-0.5000001",
    "6.0000001",
    "500.0000001",
    "1000001",
    "true",
    "null",
    "\u{a0}7\u{a0}",
];

/// JSON values where a property or a coordinate should be.
static BAD_JSON: [&str; 18] = [
    "null",
    "\"\"",
    "\"  \"",
    "\"5\"",
    "[]",
    "{}",
    "true",
    "1e400",
    "-1e400",
    "1e-400",
    "-0",
    "99999999999999999999999",
    "91",
    "-181",
    "360",
    "-1",
    "1e10",
    "\"\\ud800\"",
];

/// Geometries that are not one city's Point.
static BAD_GEOMETRIES: [&str; 9] = [
    "null",
    "{}",
    "{\"type\": \"Point\"}",
    "{\"type\": \"Point\", \"coordinates\": []}",
    "{\"type\": \"Point\", \"coordinates\": [1]}",
    "{\"type\": \"Point\", \"coordinates\": [1, 2, 3, 4]}",
    "{\"type\": \"LineString\", \"coordinates\": [[0, 0], [1, 1]]}",
    "{\"type\": \"MultiPoint\", \"coordinates\": [[0, 0]]}",
    "{\"type\": \"GeometryCollection\", \"geometries\": []}",
];

/// Whole documents that are not a collection of cities.
static BAD_DOCUMENTS: [&str; 9] = [
    "",
    "null",
    "[]",
    "{}",
    "\"\"",
    "{\"type\": \"FeatureCollection\"}",
    "{\"type\": \"FeatureCollection\", \"features\": {}}",
    "{\"type\": \"Feature\"}",
    "{\"type\": \"Point\", \"coordinates\": [1, 2]}",
];

/// Bytes that are not what a reader expects.
static BAD_BYTES: [&[u8]; 16] = [
    b"\xff",
    b"\xe9",
    b"\xc3",
    b"\x00",
    b"\r\n",
    b"\r",
    b"\n",
    b"\"",
    b",",
    b"\xef\xbb\xbf",
    b"\xfe\xff",
    b"\xed\xa0\x80",
    b"\xf4\x90\x80\x80",
    b"\xc0\x80",
    b"{",
    b"]",
];

/// A number, its value and how a file writes it.
#[derive(Debug, Clone)]
struct Num {
    value: f64,
    /// As a CSV cell (signed, padded, with an `E`: all forms a parser of numbers reads).
    csv: String,
    /// As a JSON number.
    json: String,
}

/// A number in [low, high) or at an edge.
fn num(edges: &'static [f64], low: f64, high: f64) -> impl Strategy<Value = Num> {
    (
        prop_oneof![prop::sample::select(edges), low..high],
        0..6usize,
    )
        .prop_map(|(value, form)| {
            let csv = match form {
                0 | 1 => format!("{value}"),
                2 => format!("{value:e}"),
                3 => format!("{value:E}"),
                4 => format!("{value:+}"),
                _ => format!(" {value}\t"),
            };
            let json = match form {
                2 => format!("{value:e}"),
                _ => format!("{value}"),
            };
            Num { value, csv, json }
        })
}

/// One valid row.
#[derive(Debug, Clone)]
struct Row {
    name: String,
    latitude: Num,
    longitude: Num,
    population: Num,
    radius_km: Option<Num>,
    altitude_km: Option<Num>,
    lumens_per_person: Option<Num>,
    country: String,
}

fn name() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => prop::sample::select(&NAMES[..]).prop_map(str::to_string),
        1 => any::<String>(),
    ]
    .prop_filter("a name is not blank", |s| !s.trim().is_empty())
}

fn row() -> impl Strategy<Value = Row> {
    (
        name(),
        num(&LATITUDES, -90.0, 90.0),
        num(&LONGITUDES, -180.0, 360.0),
        num(&POPULATIONS, 0.0, 1e10),
        prop::option::of(num(&RADII, 0.0, 500.0)),
        prop::option::of(num(&ALTITUDES, -0.5, 6.0)),
        prop::option::of(num(&LUMENS, 0.0, 1e6)),
        name(),
    )
        .prop_map(
            |(name, latitude, longitude, population, radius_km, altitude_km, lumens, country)| {
                Row {
                    name,
                    latitude,
                    longitude,
                    population,
                    radius_km,
                    altitude_km,
                    lumens_per_person: lumens,
                    country,
                }
            },
        )
}

/// The columns of a cities file, in the order of [`Row`]'s fields.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Col {
    Name,
    Latitude,
    Longitude,
    Population,
    RadiusKm,
    AltitudeKm,
    LumensPerPerson,
    Country,
}

const COLS: [Col; 8] = [
    Col::Name,
    Col::Latitude,
    Col::Longitude,
    Col::Population,
    Col::RadiusKm,
    Col::AltitudeKm,
    Col::LumensPerPerson,
    Col::Country,
];

impl Col {
    /// Its CSV header and GeoJSON property (`short`: `latitude` for `latitude_deg`).
    fn key(self, short: bool) -> &'static str {
        match self {
            Col::Name => "name",
            Col::Latitude if short => "latitude",
            Col::Latitude => "latitude_deg",
            Col::Longitude if short => "longitude",
            Col::Longitude => "longitude_deg",
            Col::Population => "population",
            Col::RadiusKm => "radius_km",
            Col::AltitudeKm => "altitude_km",
            Col::LumensPerPerson => "lumens_per_person",
            Col::Country => "country",
        }
    }

    fn number(self, row: &Row) -> Option<&Num> {
        match self {
            Col::Latitude => Some(&row.latitude),
            Col::Longitude => Some(&row.longitude),
            Col::Population => Some(&row.population),
            Col::RadiusKm => row.radius_km.as_ref(),
            Col::AltitudeKm => row.altitude_km.as_ref(),
            Col::LumensPerPerson => row.lumens_per_person.as_ref(),
            Col::Name | Col::Country => None,
        }
    }
}

/// A valid file's content: its columns in order, and its rows.
#[derive(Debug, Clone)]
struct Table {
    columns: Vec<Col>,
    short_keys: bool,
    rows: Vec<Row>,
}

fn table() -> impl Strategy<Value = Table> {
    (
        any::<[bool; 4]>(),
        any::<bool>(),
        any::<u64>(),
        prop::collection::vec(row(), 0..10),
    )
        .prop_map(|(optional, short_keys, order, rows)| {
            let mut columns = COLS[..4].to_vec();
            columns.extend(
                COLS[4..]
                    .iter()
                    .zip(optional)
                    .filter(|(_, on)| *on)
                    .map(|(c, _)| *c),
            );
            // Fisher-Yates by a xorshift of `order`.
            let mut x = order | 1;
            for i in (1..columns.len()).rev() {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                columns.swap(i, (x % (i as u64 + 1)) as usize);
            }
            Table {
                columns,
                short_keys,
                rows,
            }
        })
}

impl Table {
    /// The cities a reader must give for this table.
    fn cities(&self) -> Vec<City> {
        let has =
            |c: Col, n: Option<&Num>| n.filter(|_| self.columns.contains(&c)).map(|n| n.value);
        self.rows
            .iter()
            .map(|row| {
                let population = row.population.value;
                City {
                    name: row.name.trim().to_string(),
                    position: CityPosition::Geographic {
                        latitude_deg: row.latitude.value,
                        longitude_deg: row.longitude.value,
                    },
                    altitude_km: has(Col::AltitudeKm, row.altitude_km.as_ref()).unwrap_or(0.0),
                    output: CityOutput::Population { population },
                    radius_km: has(Col::RadiusKm, row.radius_km.as_ref())
                        .unwrap_or_else(|| RadiusLaw::default().radius_km(population)),
                    lumens_per_person: has(Col::LumensPerPerson, row.lumens_per_person.as_ref()),
                    f: None,
                    g: None,
                    lamp: None,
                }
            })
            .collect()
    }

    /// As CSV, lines ended by `terminator`, with the cells of `bad` ((row, column, cell) taken
    /// modulo) replaced.
    /// And the line each row starts on.
    fn csv(&self, terminator: &str, bad: &[(usize, usize, usize)]) -> (String, Vec<usize>) {
        let header: Vec<&str> = self
            .columns
            .iter()
            .map(|c| c.key(self.short_keys))
            .collect();
        let mut out = header.join(",") + terminator;
        let mut lines = Vec::new();
        for (r, row) in self.rows.iter().enumerate() {
            lines.push(last_line(out.as_bytes()));
            let cells: Vec<String> = self
                .columns
                .iter()
                .enumerate()
                .map(|(i, &c)| {
                    let replaced = bad.iter().find(|(br, bc, _)| {
                        br % self.rows.len() == r && bc % self.columns.len() == i
                    });
                    if let Some((_, _, cell)) = replaced {
                        return csv_field(BAD_CELLS[cell % BAD_CELLS.len()]);
                    }
                    match c {
                        Col::Name => csv_field(&row.name),
                        Col::Country => csv_field(&row.country),
                        _ => c.number(row).map_or(String::new(), |n| n.csv.clone()),
                    }
                })
                .collect();
            out += &cells.join(",");
            out += terminator;
        }
        (out, lines)
    }

    /// As GeoJSON: a FeatureCollection (or, `single`, its first Feature alone), with the values
    /// of `bad` ((feature, slot, value) taken modulo; slot 8 is the geometry) replaced.
    fn geojson(&self, single: bool, bad: &[(usize, usize, usize)]) -> String {
        let features: Vec<String> = self
            .rows
            .iter()
            .enumerate()
            .map(|(r, row)| {
                let replaced = |slot: usize| {
                    bad.iter()
                        .find(|(br, bs, _)| br % self.rows.len() == r && bs % 9 == slot)
                        .map(|(_, _, v)| *v)
                };
                let value = |slot: usize, good: String| match replaced(slot) {
                    Some(v) => BAD_JSON[v % BAD_JSON.len()].to_string(),
                    None => good,
                };
                let geometry = match replaced(8) {
                    Some(v) => BAD_GEOMETRIES[v % BAD_GEOMETRIES.len()].to_string(),
                    None => format!(
                        "{{\"type\": \"Point\", \"coordinates\": [{}, {}]}}",
                        value(2, row.longitude.json.clone()),
                        value(1, row.latitude.json.clone())
                    ),
                };
                let mut properties = vec![
                    format!("\"name\": {}", value(0, json_string(&row.name))),
                    format!("\"population\": {}", value(3, row.population.json.clone())),
                    "\"kind\": {\"ignored\": [1, \"two\"]}".to_string(),
                ];
                for (slot, c) in COLS.iter().enumerate().skip(4) {
                    if !self.columns.contains(c) {
                        continue;
                    }
                    let good = match c {
                        Col::Country => json_string(&row.country),
                        _ => c.number(row).map_or("null".to_string(), |n| n.json.clone()),
                    };
                    properties.push(format!("\"{}\": {}", c.key(false), value(slot, good)));
                }
                format!(
                    "{{\"type\": \"Feature\", \"geometry\": {geometry},\n \"properties\": {{{}}}}}",
                    properties.join(", ")
                )
            })
            .collect();
        match features.first() {
            Some(first) if single => first.clone(),
            _ => format!(
                "{{\"type\": \"FeatureCollection\", \"features\": [\n{}\n]}}\n",
                features.join(",\n")
            ),
        }
    }
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn json_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out + "\""
}

/// How the text is stored.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Encoding {
    Utf8,
    Utf8Bom,
    /// Each character up to U+00FF as one byte, others as `?`.
    Latin1,
    Utf16LeBom,
    Utf16BeBom,
}

fn encoding() -> impl Strategy<Value = Encoding> {
    prop_oneof![
        6 => Just(Encoding::Utf8),
        1 => Just(Encoding::Utf8Bom),
        1 => Just(Encoding::Latin1),
        1 => Just(Encoding::Utf16LeBom),
        1 => Just(Encoding::Utf16BeBom),
    ]
}

impl Encoding {
    fn encode(self, text: &str) -> Vec<u8> {
        let utf16 = |bom: [u8; 2], order: fn(u16) -> [u8; 2]| {
            let mut out = bom.to_vec();
            out.extend(text.encode_utf16().flat_map(order));
            out
        };
        match self {
            Encoding::Utf8 => text.as_bytes().to_vec(),
            Encoding::Utf8Bom => [b"\xef\xbb\xbf", text.as_bytes()].concat(),
            Encoding::Latin1 => text
                .chars()
                .map(|c| u8::try_from(c).unwrap_or(b'?'))
                .collect(),
            Encoding::Utf16LeBom => utf16([0xff, 0xfe], u16::to_le_bytes),
            Encoding::Utf16BeBom => utf16([0xfe, 0xff], u16::to_be_bytes),
        }
    }

    /// Whether a reader sees the text unchanged: UTF-8 with or without its byte order mark, and
    /// Latin-1 of ASCII.
    fn keeps(self, text: &str) -> bool {
        match self {
            Encoding::Utf8 | Encoding::Utf8Bom => true,
            Encoding::Latin1 => text.is_ascii(),
            Encoding::Utf16LeBom | Encoding::Utf16BeBom => false,
        }
    }
}

/// Damage to the stored bytes.
#[derive(Debug, Clone)]
enum Damage {
    Cut(usize),
    Insert(usize, Vec<u8>),
    Overwrite(usize, u8),
    Remove(usize, usize),
    DuplicateLine(usize),
}

fn damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        any::<usize>().prop_map(Damage::Cut),
        (any::<usize>(), prop::sample::select(&BAD_BYTES[..]))
            .prop_map(|(at, b)| Damage::Insert(at, b.to_vec())),
        (any::<usize>(), prop::collection::vec(any::<u8>(), 1..8))
            .prop_map(|(at, b)| Damage::Insert(at, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(at, b)| Damage::Overwrite(at, b)),
        (any::<usize>(), 1..64usize).prop_map(|(at, n)| Damage::Remove(at, n)),
        any::<usize>().prop_map(Damage::DuplicateLine),
    ]
}

impl Damage {
    fn apply(&self, bytes: &mut Vec<u8>) {
        let n = bytes.len();
        match self {
            Damage::Cut(at) => bytes.truncate(at % (n + 1)),
            Damage::Insert(at, b) => {
                let at = at % (n + 1);
                bytes.splice(at..at, b.iter().copied());
            }
            Damage::Overwrite(at, b) if n > 0 => bytes[at % n] = *b,
            Damage::Remove(at, len) => {
                let at = at % (n + 1);
                bytes.drain(at..(at + len).min(n));
            }
            Damage::DuplicateLine(i) => {
                let starts: Vec<usize> = std::iter::once(0)
                    .chain((0..n).filter(|&j| bytes[j] == b'\n').map(|j| j + 1))
                    .filter(|&j| j < n)
                    .collect();
                if let Some(&start) = starts.get(i % starts.len().max(1)) {
                    let end = (start..n).find(|&j| bytes[j] == b'\n').map_or(n, |j| j + 1);
                    let line = bytes[start..end].to_vec();
                    bytes.splice(start..start, line);
                }
            }
            Damage::Overwrite(..) => {}
        }
    }
}

/// How a CSV reaches the reader.
#[derive(Debug, Clone)]
enum Packing {
    Plain,
    Gzip,
    /// Two gzip members, the first of the first `n` bytes (as `cat a.gz b.gz` makes).
    TwoMembers(usize),
    /// A gzip stream cut anywhere.
    GzipCut(usize),
    /// A gzip stream with a byte changed.
    GzipOverwrite(usize, u8),
    /// A gzip stream and bytes after it.
    GzipTrailing(Vec<u8>),
}

fn packing() -> impl Strategy<Value = Packing> {
    prop_oneof![
        8 => Just(Packing::Plain),
        2 => Just(Packing::Gzip),
        1 => any::<usize>().prop_map(Packing::TwoMembers),
        2 => any::<usize>().prop_map(Packing::GzipCut),
        1 => (any::<usize>(), any::<u8>()).prop_map(|(at, b)| Packing::GzipOverwrite(at, b)),
        1 => prop::collection::vec(any::<u8>(), 1..16).prop_map(Packing::GzipTrailing),
    ]
}

fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(bytes).expect("compress in memory");
    gz.finish().expect("compress in memory")
}

impl Packing {
    fn pack(&self, bytes: &[u8]) -> Vec<u8> {
        match self {
            Packing::Plain => bytes.to_vec(),
            Packing::Gzip => gzip(bytes),
            Packing::TwoMembers(at) => {
                let at = at % (bytes.len() + 1);
                [gzip(&bytes[..at]), gzip(&bytes[at..])].concat()
            }
            Packing::GzipCut(at) => {
                let mut gz = gzip(bytes);
                gz.truncate(at % (gz.len() + 1));
                gz
            }
            Packing::GzipOverwrite(at, b) => {
                let mut gz = gzip(bytes);
                let n = gz.len();
                gz[at % n] = *b;
                gz
            }
            Packing::GzipTrailing(tail) => [gzip(bytes), tail.clone()].concat(),
        }
    }

    fn is_plain(&self) -> bool {
        matches!(self, Packing::Plain)
    }

    /// Whether the reader gets the bytes back whole.
    fn keeps(&self) -> bool {
        matches!(
            self,
            Packing::Plain | Packing::Gzip | Packing::TwoMembers(_)
        )
    }
}

/// Reads `bytes` through `read_cities_file` as a scratch file whose name ends as `name` does;
/// and the path it is named by in errors.
fn through_the_file_entry(name: &str, bytes: &[u8]) -> (Result<Vec<City>, SceneError>, String) {
    let (stem, ext) = name.split_once('.').expect("a name with an extension");
    let mut file = tempfile::Builder::new()
        .prefix(stem)
        .suffix(&format!(".{ext}"))
        .tempfile()
        .expect("a scratch file");
    file.write_all(bytes).expect("write a scratch file");
    file.flush().expect("write a scratch file");
    let result = read_cities_file(file.path(), RadiusLaw::default(), &all);
    (result, file.path().display().to_string())
}

/// What a read must give.
struct Expect<'e> {
    /// The file every problem must name.
    file: &'e str,
    /// Exactly these cities (a file undamaged, in an encoding the reader reads).
    cities: Option<&'e [City]>,
    /// Refused (a UTF-16 file).
    refused: bool,
    /// Every problem but an I/O one has a line, at most this one.
    lines_up_to: Option<usize>,
    /// Every problem is at one of these lines (those of the rows of bad cells).
    lines_in: Option<Vec<usize>>,
    /// How far a number read may be from the one written, units in the last place.
    ulps: f64,
}

/// The line after the last line end (CR, LF or CRLF) of `bytes`: the last line a problem can be on.
fn last_line(bytes: &[u8]) -> usize {
    let crlf = bytes.windows(2).filter(|w| w == b"\r\n").count();
    bytes.iter().filter(|&&b| b == b'\n' || b == b'\r').count() - crlf + 1
}

fn check_read(result: Result<Vec<City>, SceneError>, expect: &Expect) -> TestCaseResult {
    match (result, expect.cities) {
        (Ok(cities), Some(wanted)) => {
            let same = cities.len() == wanted.len()
                && cities
                    .iter()
                    .zip(wanted)
                    .all(|(a, b)| same_city(a, b, expect.ulps));
            prop_assert!(same, "read\n{cities:?}\nnot\n{wanted:?}");
            Ok(())
        }
        (Ok(cities), None) => {
            prop_assert!(!expect.refused, "a file to refuse read as {cities:?}");
            for c in cities.iter().take(12).filter(|c| c.name.len() < 200) {
                check_city(c)?;
                let e = scene_of(c).validate().err();
                prop_assert!(
                    e.is_none(),
                    "a city read from a file, refused by a scene: {e:?}"
                );
            }
            cities.iter().try_for_each(check_city)
        }
        (Err(e), wanted) => {
            prop_assert!(wanted.is_none(), "a good file refused: {e}");
            check_error(&e, expect)
        }
    }
}

/// Whether `a` is `b`, with its numbers at most `ulps` units in the last place away (a JSON
/// parser's best effort; 0 for CSV).
fn same_city(a: &City, b: &City, ulps: f64) -> bool {
    let close = |x: f64, y: f64| {
        x == y || (x - y).abs() <= ulps * f64::EPSILON * x.abs().max(y.abs()).max(f64::MIN_POSITIVE)
    };
    let numbers = |c: &City| {
        let (CityPosition::Geographic {
            latitude_deg,
            longitude_deg,
        }
        | CityPosition::Local {
            east_km: latitude_deg,
            north_km: longitude_deg,
        }) = c.position;
        let (CityOutput::Population { population: p }
        | CityOutput::UpwardFlux { upward_flux_lm: p }) = c.output;
        [
            latitude_deg,
            longitude_deg,
            p,
            c.altitude_km,
            c.radius_km,
            c.lumens_per_person.unwrap_or(-1.0),
        ]
    };
    a.name == b.name
        && std::mem::discriminant(&a.position) == std::mem::discriminant(&b.position)
        && a.lumens_per_person.is_some() == b.lumens_per_person.is_some()
        && (a.f, a.g, &a.lamp) == (b.f, b.g, &b.lamp)
        && numbers(a).iter().zip(numbers(b)).all(|(&x, y)| close(x, y))
}

/// A scene of `city` alone, its observer 0.5° of latitude (55 km) away: the scene's own checks of
/// a city, beside those of the reader.
fn scene_of(city: &City) -> Scene {
    let mut scene = Scene::default();
    if let CityPosition::Geographic {
        latitude_deg,
        longitude_deg,
    } = city.position
    {
        let step = if latitude_deg > 0.0 { -0.5 } else { 0.5 };
        scene.observer.latitude_deg = Some(latitude_deg + step);
        scene.observer.longitude_deg = Some(longitude_deg);
    }
    scene.cities = vec![city.clone()];
    scene
}

/// A city in the ranges of a `[[city]]` table, from a file (so by latitude and longitude).
fn check_city(c: &City) -> TestCaseResult {
    prop_assert!(
        !c.name.is_empty() && c.name.trim() == c.name,
        "name {:?}",
        c.name
    );
    let CityPosition::Geographic {
        latitude_deg,
        longitude_deg,
    } = c.position
    else {
        return Err(TestCaseError::fail(format!("{c:?} is not on the globe")));
    };
    let CityOutput::Population { population } = c.output else {
        return Err(TestCaseError::fail(format!("{c:?} has no population")));
    };
    prop_assert!(
        (-90.0..=90.0).contains(&latitude_deg)
            && (-180.0..360.0).contains(&longitude_deg)
            && (0.0..=1e10).contains(&population)
            && (0.0..=500.0).contains(&c.radius_km)
            && (-0.5..=6.0).contains(&c.altitude_km)
            && c.lumens_per_person.is_none_or(|l| (0.0..=1e6).contains(&l))
            && c.f.is_none()
            && c.g.is_none()
            && c.lamp.is_none(),
        "{c:?}"
    );
    Ok(())
}

/// A clean error: it names the file (each problem does), it is short, and its problems are at
/// lines of the file where they have one.
fn check_error(e: &SceneError, expect: &Expect) -> TestCaseResult {
    let message = e.to_string();
    prop_assert!(
        message.contains(expect.file),
        "an error that does not name {}: {message}",
        expect.file
    );
    let problems = e.problems();
    prop_assert!(
        !problems.is_empty() && problems.len() <= 101,
        "{} problems",
        problems.len()
    );
    for p in &problems {
        prop_assert!(
            p.file == expect.file,
            "a problem of {}, not {}: {p}",
            p.file,
            expect.file
        );
        prop_assert!(
            p.key.len() + p.message.len() <= MAX_PROBLEM_BYTES,
            "a problem of {} bytes: {:.300}",
            p.key.len() + p.message.len(),
            p.to_string()
        );
        let summary = p.message.ends_with("more problems not listed");
        if let Some(lines) = &expect.lines_in {
            prop_assert!(
                p.line.is_some_and(|l| lines.contains(&l)),
                "a problem at line {:?}, not one of {lines:?}: {p}",
                p.line
            );
        }
        if let (Some(last), false) = (expect.lines_up_to, summary) {
            prop_assert!(
                p.line.is_some_and(|l| (1..=last).contains(&l)),
                "a problem at line {:?} of a file of {last}: {p}",
                p.line
            );
        }
    }
    Ok(())
}

/// One CSV case: a valid table, bad cells, an encoding, damage, a packing, and whether it goes
/// through the file entry.
type CsvCase = (
    Table,
    Vec<(usize, usize, usize)>,
    usize,
    Encoding,
    Vec<Damage>,
    Packing,
    bool,
);

fn csv_case() -> impl Strategy<Value = CsvCase> {
    (
        table(),
        prop::collection::vec(any::<(usize, usize, usize)>(), 0..2),
        0..3usize,
        encoding(),
        prop::collection::vec(damage(), 0..3),
        packing(),
        prop::bool::weighted(0.125),
    )
}

fn check_csv_case(case: CsvCase) -> TestCaseResult {
    let (table, bad, terminator, encoding, damage, packing, file_entry) = case;
    let bad = if table.rows.is_empty() {
        Vec::new()
    } else {
        bad
    };
    let (text, lines) = table.csv(["\n", "\r\n", "\r"][terminator], &bad);
    let mut bytes = encoding.encode(&text);
    for d in &damage {
        d.apply(&mut bytes);
    }
    let packed = packing.pack(&bytes);
    let wanted = table.cities();
    let whole = bad.is_empty() && damage.is_empty() && encoding.keeps(&text) && packing.keeps();
    let (result, file) = if file_entry {
        let name = match &packing {
            Packing::Plain if table.short_keys => "FUZZ.CSV",
            Packing::Plain => "fuzz.csv",
            _ => "fuzz.csv.gz",
        };
        through_the_file_entry(name, &packed)
    } else if packing.is_plain() {
        (
            read_csv(&packed[..], CSV_FILE, RadiusLaw::default(), &all),
            CSV_FILE.to_string(),
        )
    } else {
        let gz = flate2::read::MultiGzDecoder::new(&packed[..]);
        (
            read_csv(gz, CSV_FILE, RadiusLaw::default(), &all),
            CSV_FILE.to_string(),
        )
    };
    check_read(
        result,
        &Expect {
            file: &file,
            cities: whole.then_some(&wanted[..]),
            refused: matches!(encoding, Encoding::Utf16LeBom | Encoding::Utf16BeBom),
            // A gzip stream's problems may be I/O ones, without a line.
            lines_up_to: packing.keeps().then(|| last_line(&bytes)),
            // Undamaged, the problems are those of the bad cells, at their rows.
            lines_in: (damage.is_empty() && encoding.keeps(&text) && packing.keeps()).then(|| {
                let rows = bad.iter().map(|(r, _, _)| lines[r % lines.len()]);
                rows.collect()
            }),
            ulps: 0.0,
        },
    )
}

#[test]
fn mutated_csv_files_read_or_give_a_clean_error() {
    run_on_every_core("CSV", fuzz_cases(), csv_case, check_csv_case);
}

/// One GeoJSON case: a valid table, bad values, a single feature or a bad document instead, an
/// encoding, damage, and whether it goes through the file entry.
type GeoJsonCase = (
    Table,
    Vec<(usize, usize, usize)>,
    (bool, Option<usize>),
    Encoding,
    Vec<Damage>,
    bool,
);

fn geojson_case() -> impl Strategy<Value = GeoJsonCase> {
    (
        table(),
        prop::collection::vec(any::<(usize, usize, usize)>(), 0..2),
        (any::<bool>(), prop::option::weighted(0.05, any::<usize>())),
        encoding(),
        prop::collection::vec(damage(), 0..3),
        prop::bool::weighted(0.125),
    )
}

fn check_geojson_case(case: GeoJsonCase) -> TestCaseResult {
    let (table, bad, (single, document), encoding, damage, file_entry) = case;
    let bad = if table.rows.is_empty() {
        Vec::new()
    } else {
        bad
    };
    let text = match document {
        Some(d) => BAD_DOCUMENTS[d % BAD_DOCUMENTS.len()].to_string(),
        None => table.geojson(single, &bad),
    };
    let mut bytes = encoding.encode(&text);
    for d in &damage {
        d.apply(&mut bytes);
    }
    let wanted = table.cities();
    let wanted = if single {
        &wanted[..wanted.len().min(1)]
    } else {
        &wanted[..]
    };
    let whole = bad.is_empty() && document.is_none() && damage.is_empty() && encoding.keeps(&text);
    let (result, file) = match std::str::from_utf8(&bytes) {
        Ok(text) if !file_entry => (
            read_geojson(text, GEOJSON_FILE, RadiusLaw::default(), &all),
            GEOJSON_FILE.to_string(),
        ),
        _ => through_the_file_entry(if single { "fuzz.json" } else { "fuzz.geojson" }, &bytes),
    };
    check_read(
        result,
        &Expect {
            file: &file,
            cities: whole.then_some(wanted),
            refused: matches!(encoding, Encoding::Utf16LeBom | Encoding::Utf16BeBom),
            lines_up_to: None,
            lines_in: None,
            ulps: 4.0,
        },
    )
}

#[test]
fn mutated_geojson_files_read_or_give_a_clean_error() {
    run_on_every_core("GeoJSON", fuzz_cases(), geojson_case, check_geojson_case);
}

/// The cities file of the defect tests, in every script of [`NAMES`], lines ended by `ending`.
fn towns_csv_ended(ending: &str) -> String {
    let mut out = format!("name,latitude_deg,longitude_deg,population,radius_km{ending}");
    for (i, name) in NAMES.iter().enumerate() {
        let lat = -90.0 + i as f64 * 180.0 / NAMES.len() as f64;
        let radius = if i % 2 == 0 { "" } else { "2.5" };
        out += &format!(
            "{},{lat},{},{},{radius}{ending}",
            csv_field(name),
            i * 10,
            i * 1000
        );
    }
    out
}

fn towns_csv() -> String {
    towns_csv_ended("\n")
}

fn read_towns(bytes: &[u8]) -> Result<Vec<City>, SceneError> {
    read_csv(bytes, CSV_FILE, RadiusLaw::default(), &all)
}

fn refused(result: Result<Vec<City>, SceneError>) -> SceneError {
    match result {
        Ok(cities) => panic!("bad input must be refused, read {} cities", cities.len()),
        Err(e) => e,
    }
}

/// The check of the fuzzers, for one input.
fn assert_clean(result: Result<Vec<City>, SceneError>, file: &str, lines_up_to: Option<usize>) {
    let expect = Expect {
        file,
        cities: None,
        refused: false,
        lines_up_to,
        lines_in: None,
        ulps: 0.0,
    };
    if let Err(e) = check_read(result, &expect) {
        panic!("{e}");
    }
}

#[test]
fn a_utf8_byte_order_mark_before_a_geojson_file_is_skipped() {
    // Found by the GeoJSON fuzzer: the mark that Windows editors write made every such file
    // "not GeoJSON: expected value at line 1 column 1".
    let table = Table {
        columns: COLS[..4].to_vec(),
        short_keys: false,
        rows: Vec::new(),
    };
    let text = table.geojson(false, &[]).replace(
        "[\n\n]",
        "[{\"type\": \"Feature\", \"geometry\": {\"type\": \"Point\", \"coordinates\": [-110.9, 32.2]}, \"properties\": {\"name\": \"Tucson\", \"population\": 531641}}]",
    );
    let with_mark = format!("\u{feff}{text}");
    let cities = read_geojson(&with_mark, GEOJSON_FILE, RadiusLaw::default(), &all);
    assert_eq!(cities.map(|c| c.len()), Ok(1));
    let (cities, _) = through_the_file_entry("towns.geojson", with_mark.as_bytes());
    assert_eq!(cities.map(|c| c.len()), Ok(1));
}

#[test]
fn a_gzip_file_of_two_members_is_read_whole() {
    // Found by the CSV fuzzer: `cat a.csv.gz b.csv.gz` is a gzip file of two members, and the
    // file entry read the first alone, dropping the cities of the second without a word.
    let text = towns_csv();
    let whole = read_towns(text.as_bytes()).expect("a good file");
    let half = text.len() / 2;
    let cut = text[..half].rfind('\n').expect("two lines") + 1;
    let two = Packing::TwoMembers(cut).pack(text.as_bytes());
    let (cities, _) = through_the_file_entry("towns.csv.gz", &two);
    assert_eq!(cities, Ok(whole));
}

#[test]
fn a_utf8_byte_order_mark_before_a_csv_file_is_skipped_however_it_is_read() {
    // Spreadsheets save "CSV UTF-8" with the mark. The csv crate skips it only when its first
    // read holds all three bytes: a reader that gives them one at a time (a gzip stream whose
    // first member ends inside the mark) made a column "\u{feff}name".
    let text = towns_csv();
    let whole = read_towns(text.as_bytes()).expect("a good file");
    let marked = Encoding::Utf8Bom.encode(&text);
    assert_eq!(read_towns(&marked), Ok(whole.clone()));
    /// A reader of one byte a read.
    struct OneAtATime<'b>(&'b [u8]);
    impl Read for OneAtATime<'_> {
        fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
            let n = self.0.len().min(out.len()).min(1);
            out[..n].copy_from_slice(&self.0[..n]);
            self.0 = &self.0[n..];
            Ok(n)
        }
    }
    let one_at_a_time = OneAtATime(&marked);
    let cities = read_csv(one_at_a_time, CSV_FILE, RadiusLaw::default(), &all);
    assert_eq!(cities.as_ref().map(|c| c.len()), Ok(whole.len()));
    for at in 1..3 {
        let (cities, _) =
            through_the_file_entry("towns.csv.gz", &Packing::TwoMembers(at).pack(&marked));
        assert_eq!(cities.as_ref().map(|c| c.len()), Ok(whole.len()), "{at}");
    }
}

#[test]
fn a_utf16_file_is_refused_saying_so() {
    let text = towns_csv();
    for encoding in [Encoding::Utf16LeBom, Encoding::Utf16BeBom] {
        let bytes = encoding.encode(&text);
        let m = refused(read_towns(&bytes)).to_string();
        assert!(
            m.contains("fuzz-towns.csv:1:")
                && m.contains("UTF-16")
                && m.contains("save it as UTF-8"),
            "{m}"
        );
        let (result, file) = through_the_file_entry("towns.geojson", &bytes);
        let m = refused(result).to_string();
        assert!(
            m.contains(&format!("{file}:1:")) && m.contains("UTF-16"),
            "{m}"
        );
    }
}

#[test]
fn latin1_nul_and_line_endings_give_cities_or_errors_at_their_line() {
    let text = towns_csv();
    // Latin-1: the first row of a non-ASCII name is refused, at its line.
    let latin1 = Encoding::Latin1.encode(&text);
    let e = refused(read_towns(&latin1));
    let first = NAMES
        .iter()
        .position(|n| !n.is_ascii())
        .expect("a non-ASCII name");
    assert_eq!(e.problems()[0].line, Some(first + 2), "{e}");
    assert_clean(Err(e), CSV_FILE, Some(last_line(&latin1)));
    // NUL bytes are characters of a name, and CRLF or CR ends a line as LF does.
    let whole = read_towns(text.as_bytes()).expect("a good file");
    assert!(whole.iter().any(|c| c.name.contains('\0')));
    for ending in ["\r\n", "\r"] {
        assert_eq!(
            read_towns(towns_csv_ended(ending).as_bytes()),
            Ok(whole.clone())
        );
    }
    // A GeoJSON file of Latin-1 is refused at the line of its first such byte.
    let geojson =
        "{\"type\": \"FeatureCollection\",\n\"features\": [\n{\"name\": \"Z\u{fc}rich\"}]}";
    let (result, file) = through_the_file_entry("towns.geojson", &Encoding::Latin1.encode(geojson));
    let m = refused(result).to_string();
    assert!(
        m.contains(&format!("{file}:3:")) && m.contains("not UTF-8"),
        "{m}"
    );
}

#[test]
fn a_row_is_named_at_its_line_after_crlf_cr_and_blank_lines() {
    // Found writing the line check of the fuzzer: the csv crate starts a record where the last
    // one ended, so in a file of CRLF line ends (any from Windows) every row was named one line
    // too early, after a blank line a row was named at the blank line, and in a file of CR line
    // ends every row was on line 1.
    for ending in ["\n", "\r\n", "\r"] {
        let rows = [
            "A,1,2,3",
            "B,91,2,3",
            "C,1,2,3",
            "",
            "D,91,2,3",
            "\"E\nx\",1,2,3",
            "F,91,2,3",
        ];
        let text = format!(
            "name,latitude_deg,longitude_deg,population{ending}{}",
            rows.join(ending)
        );
        let e = refused(read_towns(text.as_bytes()));
        let lines: Vec<Option<usize>> = e.problems().iter().map(|p| p.line).collect();
        assert_eq!(lines, vec![Some(3), Some(6), Some(9)], "{ending:?}: {e}");
        let blank = format!("{ending}{ending}name,latitude_deg,longitude{ending}A,1,2{ending}");
        let e = refused(read_towns(blank.as_bytes()));
        assert_eq!(e.problems()[0].line, Some(3), "{ending:?}: {e}");
    }
}

#[test]
fn every_cut_of_a_file_and_of_its_gzip_stream_is_clean() {
    let text = towns_csv();
    let bytes = text.as_bytes();
    for at in 0..=bytes.len() {
        let cut = &bytes[..at];
        assert_clean(read_towns(cut), CSV_FILE, Some(last_line(cut)));
    }
    let gz = gzip(bytes);
    for at in 0..=gz.len() {
        let stream = flate2::read::MultiGzDecoder::new(&gz[..at]);
        assert_clean(
            read_csv(stream, CSV_FILE, RadiusLaw::default(), &all),
            CSV_FILE,
            None,
        );
    }
    let table = Table {
        columns: COLS.to_vec(),
        short_keys: false,
        rows: Vec::new(),
    };
    let rows = read_towns(bytes).expect("a good file");
    let geojson = table.geojson(false, &[]);
    for at in (0..=geojson.len()).filter(|&i| geojson.is_char_boundary(i)) {
        let result = read_geojson(&geojson[..at], GEOJSON_FILE, RadiusLaw::default(), &all);
        assert_clean(result, GEOJSON_FILE, None);
    }
    assert!(!rows.is_empty());
}

/// 10 MB: a field larger than any real one.
const HUGE: usize = 10_000_000;

#[test]
fn huge_fields_read_or_give_a_short_error() {
    let header = "name,latitude_deg,longitude_deg,population\n";
    // A 10 MB name is a name.
    let name = "x".repeat(HUGE);
    let cities = read_towns(format!("{header}{name},1,2,3\n").as_bytes()).expect("a long name");
    assert_eq!(cities[0].name.len(), HUGE);
    // A number of a million digits: after a point, a number; before it, out of range.
    let digits = "1".repeat(1_000_000);
    let cities = read_towns(format!("{header}A,0.{digits},2,3\n").as_bytes()).expect("0.111…");
    assert!(
        matches!(cities[0].position, CityPosition::Geographic { latitude_deg, .. } if (latitude_deg - 1.0 / 9.0).abs() < 1e-15)
    );
    for row in [
        format!("A,1,2,{digits}"),
        format!("A,{name},2,3"),
        format!("A,1,2,3{name}"),
    ] {
        let text = format!("{header}{row}\n");
        let result = read_towns(text.as_bytes());
        let e = refused(result.clone());
        assert!(
            e.to_string()
                .starts_with("invalid scene (1 problem):\n  fuzz-towns.csv:2: `"),
            "{e:.300}"
        );
        assert_clean(result, CSV_FILE, Some(2));
    }
    // A 10 MB column name.
    let result = read_towns(format!("{name},{header}").as_bytes());
    assert_clean(result, CSV_FILE, Some(2));
    // In GeoJSON: a 10 MB name, a million digits, 10 MB where a number goes, a 10 MB type, and
    // arrays nested a million deep.
    let feature = |name: &str, population: &str| {
        format!(
            "{{\"type\": \"Feature\", \"geometry\": {{\"type\": \"Point\", \"coordinates\": [1, 2]}}, \"properties\": {{\"name\": \"{name}\", \"population\": {population}}}}}"
        )
    };
    let read = |text: &str| read_geojson(text, GEOJSON_FILE, RadiusLaw::default(), &all);
    assert_eq!(
        read(&feature(&name, "3")).map(|c| c[0].name.len()),
        Ok(HUGE)
    );
    for text in [
        feature("A", &digits),
        feature("A", &format!("\"{name}\"")),
        feature("A", &format!("[{}]", "0,".repeat(HUGE / 2) + "0")),
        format!("{{\"type\": \"{name}\"}}"),
        "[".repeat(1_000_000),
    ] {
        let result = read(&text);
        refused(result.clone());
        assert_clean(result, GEOJSON_FILE, None);
    }
}

/// A CSV of generated rows, made as it is read (a million rows are 40 MB that nobody needs to
/// hold): row `i` is `town i` at a latitude and longitude that sweep their ranges; `bad` rows have
/// a latitude of 91.
struct GeneratedCsv {
    rows: u64,
    next: u64,
    bad: bool,
    chunk: Vec<u8>,
    at: usize,
}

impl GeneratedCsv {
    fn new(rows: u64, bad: bool) -> Self {
        GeneratedCsv {
            rows,
            next: 0,
            bad,
            chunk: b"name,latitude_deg,longitude_deg,population,radius_km,country\n".to_vec(),
            at: 0,
        }
    }

    /// Row `i`'s latitude and longitude.
    fn position(i: u64) -> (f64, f64) {
        (
            -90.0 + (i % 18_001) as f64 * 0.01,
            -180.0 + (i % 54_000) as f64 * 0.01,
        )
    }
}

impl Read for GeneratedCsv {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        if self.at == self.chunk.len() {
            self.chunk.clear();
            self.at = 0;
            let end = (self.next + 4096).min(self.rows);
            for i in self.next..end {
                let (lat, lon) = Self::position(i);
                let lat = if self.bad { 91.0 } else { lat };
                let radius = if i % 2 == 0 { "" } else { "1.5" };
                writeln!(
                    self.chunk,
                    "town {i},{lat},{lon},{},{radius},XX",
                    i % 100_000 * 10
                )?;
            }
            self.next = end;
        }
        let n = out.len().min(self.chunk.len() - self.at);
        out[..n].copy_from_slice(&self.chunk[self.at..self.at + n]);
        self.at += n;
        Ok(n)
    }
}

/// Reads `rows` generated rows from `input`, checking every city.
fn read_generated(rows: u64, input: impl Read) -> Vec<City> {
    let cities =
        read_csv(input, CSV_FILE, RadiusLaw::default(), &all).expect("generated rows are good");
    check_generated(rows, &cities);
    cities
}

fn check_generated(rows: u64, cities: &[City]) {
    assert_eq!(cities.len() as u64, rows);
    for (i, c) in cities.iter().enumerate() {
        let (lat, lon) = GeneratedCsv::position(i as u64);
        assert!(
            c.position
                == CityPosition::Geographic {
                    latitude_deg: lat,
                    longitude_deg: lon
                },
            "row {i}: {c:?}"
        );
        check_city(c).unwrap_or_else(|e| panic!("row {i}: {e}"));
    }
    assert_eq!(
        cities.last().map(|c| c.name.clone()),
        Some(format!("town {}", rows - 1))
    );
}

#[test]
fn a_million_rows_read_and_a_million_bad_ones_list_a_hundred() {
    read_generated(1_000_000, GeneratedCsv::new(1_000_000, false));
    let e = refused(read_csv(
        GeneratedCsv::new(1_000_000, true),
        CSV_FILE,
        RadiusLaw::default(),
        &all,
    ));
    let problems = e.problems();
    assert_eq!(problems.len(), 101);
    assert_eq!(problems[99].line, Some(101));
    assert!(
        problems[100].message.contains("and 999900 more problems"),
        "{}",
        problems[100]
    );
}

/// The peak resident memory of this process, bytes (Linux's VmHWM).
fn peak_resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// The stated bound of reading a cities file (docs/fuzzing.md, "Big inputs"): bytes a kept city.
const BYTES_A_CITY: u64 = 250;

#[test]
#[ignore = "a measurement of gigabytes: scripts/measure_city_files.sh runs it"]
fn ten_million_rows_read_within_the_stated_memory() {
    let rows: u64 = std::env::var("SKYGLOW_CITY_ROWS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000_000);
    // A file on disk, written as it is made, read through the file entry.
    let dir = tempfile::tempdir().expect("a scratch folder");
    let path = dir.path().join("towns.csv");
    let mut file = std::io::BufWriter::new(std::fs::File::create(&path).expect("a scratch file"));
    std::io::copy(&mut GeneratedCsv::new(rows, false), &mut file).expect("write the rows");
    file.flush().expect("write the rows");
    drop(file);
    let size = std::fs::metadata(&path).expect("the file").len();
    let before = peak_resident_bytes().expect("Linux's /proc/self/status");
    let started = std::time::Instant::now();
    let cities =
        read_cities_file(&path, RadiusLaw::default(), &all).expect("generated rows are good");
    let seconds = started.elapsed().as_secs_f64();
    let peak = peak_resident_bytes().expect("Linux's /proc/self/status");
    check_generated(rows, &cities);
    eprintln!(
        "{rows} rows ({:.0} MB of CSV) read in {seconds:.1} s: cities of {} bytes each; peak resident memory {:.0} MB ({:.0} MB before), {:.0} bytes a row",
        size as f64 / 1e6,
        std::mem::size_of::<City>(),
        peak as f64 / 1e6,
        before as f64 / 1e6,
        (peak - before) as f64 / rows as f64
    );
    assert!(
        peak - before <= BYTES_A_CITY * rows,
        "{rows} rows took {} bytes, more than the stated {BYTES_A_CITY} a row",
        peak - before
    );
}

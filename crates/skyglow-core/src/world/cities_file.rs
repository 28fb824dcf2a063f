//! City lists from files: `[cities] file = "towns.csv"` (or `.csv.gz`, `.geojson`, `.json`), one
//! city a row with the keys of a `[[city]]` table, every city by latitude and longitude. Every bad
//! row is reported, each with the file, the line and the column, and then nothing is used.
//!
//! A city without a `radius_km` gets one from its population by [`RadiusLaw`]: a disk of the
//! population at a stated urban density.
//!
//! Files are UTF-8 text: a UTF-8 byte order mark is skipped, UTF-16 is refused saying so, and a
//! byte that is not UTF-8 is an error at its line. A CSV line ends in LF, CRLF or CR. A file is
//! read as it streams (gzip of one member or several): memory is that of the cities kept, 160
//! bytes a city and its name's allocation, about 190 bytes a city of a short name, so 10,000,000
//! rows kept peak at 1.9 GB (docs/fuzzing.md, "Big inputs").

use crate::error::{Problem, SceneError};
use crate::scene::{City, CityOutput, CityPosition};
use skyglow_model::geo::{self, GeoPoint};
use std::f64::consts::PI;
use std::io::Read;
use std::path::Path;

/// The default urban density of [`RadiusLaw`], people per km²: the average of the world's 684
/// urban areas of more than 500,000 people, 7,500 per km² (Demographia, "World Urban Population
/// Density by Country & Area", data of 2006-02-15, http://demographia.com/db-intlua-area2000.htm).
/// The same table gives 1,150 for the United States, 3,050 for Europe's high-income urban areas,
/// 10,550 for China and 15,700 for India: set `[cities] people_per_km2` for a region.
pub(crate) const DEFAULT_PEOPLE_PER_KM2: f64 = 7500.0;

/// The largest disk a scene accepts, km (the `[[city]] radius_km` range).
pub(crate) const MAX_CITY_RADIUS_KM: f64 = 500.0;

/// At most this many problems are listed (a file of 100,000 bad rows would drown the first).
pub(crate) const MAX_LISTED_PROBLEMS: usize = 100;

/// A city's radius from its population: the disk that holds `P` people at a uniform density ρ,
/// R = √(P / (π ρ)), as docs/model.md 9 suggests ("Radius against population"). 1,000 people are a
/// disk of 0.21 km, 500,000 of 4.6 km, 10 million of 20.6 km at the default density.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadiusLaw {
    /// Urban population density, people per km² (positive).
    pub people_per_km2: f64,
}

impl Default for RadiusLaw {
    fn default() -> Self {
        RadiusLaw {
            people_per_km2: DEFAULT_PEOPLE_PER_KM2,
        }
    }
}

impl RadiusLaw {
    /// The radius of a city of `population` people, km (at most [`MAX_CITY_RADIUS_KM`]).
    pub fn radius_km(&self, population: f64) -> f64 {
        (population.max(0.0) / (PI * self.people_per_km2))
            .sqrt()
            .min(MAX_CITY_RADIUS_KM)
    }
}

/// Read the cities of `path` (CSV, gzip-compressed CSV, or GeoJSON by its extension), keeping
/// those whose position passes `keep`. Every row is checked, kept or not.
pub fn read_cities_file(
    path: &Path,
    law: RadiusLaw,
    keep: &dyn Fn(GeoPoint) -> bool,
) -> Result<Vec<City>, SceneError> {
    let file = path.display().to_string();
    let io = |e: std::io::Error| SceneError::Io {
        file: file.clone(),
        message: e.to_string(),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    if name.ends_with(".csv") {
        read_csv(std::fs::File::open(path).map_err(io)?, &file, law, keep)
    } else if name.ends_with(".csv.gz") {
        // Every member: `cat a.csv.gz b.csv.gz` (and `gzip >>`) make one file of two, and a
        // reader of the first alone would drop the rest without a word.
        let gz = flate2::read::MultiGzDecoder::new(std::fs::File::open(path).map_err(io)?);
        read_csv(gz, &file, law, keep)
    } else if name.ends_with(".geojson") || name.ends_with(".json") {
        let bytes = std::fs::read(path).map_err(io)?;
        let text = utf8_text(&bytes).map_err(|(line, why)| {
            let mut problems = Problems::new(&file);
            problems.push(Some(line), "", &why);
            problems.into_error()
        })?;
        read_geojson(text, &file, law, keep)
    } else {
        Err(SceneError::Invalid {
            file: file.clone(),
            problems: vec![Problem::new(
                &file,
                None,
                "",
                "a cities file must end in .csv, .csv.gz, .geojson or .json",
            )],
        })
    }
}

/// At most this many characters of a cell are quoted in a message (a 10 MB cell would make a
/// 10 MB message, a hundred of them a gigabyte).
const MAX_QUOTED_CHARS: usize = 40;

/// At most this many characters of a parser's message are kept (it may quote the input).
const MAX_MESSAGE_CHARS: usize = 300;

/// `text` whole up to `max` characters, else its start and its length.
fn quote(text: &str, max: usize) -> std::borrow::Cow<'_, str> {
    match text.char_indices().nth(max) {
        None => text.into(),
        Some((cut, _)) => format!("{}… ({} bytes in all)", &text[..cut], text.len()).into(),
    }
}

/// The byte order mark of UTF-8, which spreadsheets write at the start of a "CSV UTF-8" file.
const UTF8_BOM: &[u8] = b"\xef\xbb\xbf";

/// Why a file that starts with `head` is not read: UTF-16 (or UTF-32) by its byte order mark.
fn utf16_problem(head: &[u8]) -> Option<String> {
    (head.starts_with(&[0xff, 0xfe]) || head.starts_with(&[0xfe, 0xff])).then(|| {
        "the file is UTF-16 (it starts with a UTF-16 byte order mark): save it as UTF-8".to_string()
    })
}

/// `bytes` as text, without a UTF-8 byte order mark; or the line and why not.
fn utf8_text(bytes: &[u8]) -> Result<&str, (usize, String)> {
    if let Some(why) = utf16_problem(bytes) {
        return Err((1, why));
    }
    let bytes = bytes.strip_prefix(UTF8_BOM).unwrap_or(bytes);
    std::str::from_utf8(bytes).map_err(|e| {
        let valid = &bytes[..e.valid_up_to()];
        let line = 1 + valid.iter().filter(|&&b| b == b'\n').count();
        let column = 1 + valid.iter().rev().take_while(|&&b| b != b'\n').count();
        let byte = bytes[e.valid_up_to()];
        (
            line,
            format!("not UTF-8 text (byte {byte:#04x} at column {column}): save the file as UTF-8"),
        )
    })
}

/// `input` past a UTF-8 byte order mark; or the problem of its start (UTF-16, or an I/O error).
fn past_byte_order_mark<R: Read>(mut input: R) -> Result<impl Read, String> {
    let mut head = [0u8; 3];
    let mut n = 0;
    while n < head.len() {
        match input.read(&mut head[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(format!("cannot read the start of the file: {e}")),
        }
    }
    let head = &head[..n];
    if let Some(why) = utf16_problem(head) {
        return Err(why);
    }
    let skip = if head == UTF8_BOM { n } else { 0 };
    Ok(std::io::Cursor::new(head[skip..].to_vec()).chain(input))
}

/// The columns of a cities CSV, in the names of `[[city]]` keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Column {
    Name,
    Latitude,
    Longitude,
    Population,
    RadiusKm,
    AltitudeKm,
    LumensPerPerson,
    /// Read and not used (the dataset's `country`).
    Country,
}

impl Column {
    const REQUIRED: [Column; 4] = [
        Column::Name,
        Column::Latitude,
        Column::Longitude,
        Column::Population,
    ];
    const ACCEPTED: &'static str = "name, latitude_deg (or latitude), longitude_deg (or longitude), population, radius_km, altitude_km, lumens_per_person, country";

    fn from_header(name: &str) -> Option<Column> {
        Some(match name {
            "name" => Column::Name,
            "latitude_deg" | "latitude" => Column::Latitude,
            "longitude_deg" | "longitude" => Column::Longitude,
            "population" => Column::Population,
            "radius_km" => Column::RadiusKm,
            "altitude_km" => Column::AltitudeKm,
            "lumens_per_person" => Column::LumensPerPerson,
            "country" => Column::Country,
            _ => return None,
        })
    }

    fn key(self) -> &'static str {
        match self {
            Column::Name => "name",
            Column::Latitude => "latitude_deg",
            Column::Longitude => "longitude_deg",
            Column::Population => "population",
            Column::RadiusKm => "radius_km",
            Column::AltitudeKm => "altitude_km",
            Column::LumensPerPerson => "lumens_per_person",
            Column::Country => "country",
        }
    }

    /// The range of a numeric column, with the reason: the `[[city]]` ranges of scene.rs.
    fn check(self, v: f64) -> Option<String> {
        let (min, max, why) = match self {
            Column::Latitude => return geo::check_latitude(v),
            Column::Longitude => return geo::check_longitude(v),
            Column::Population => (0.0, 1.0e10, "a number of people, not negative"),
            Column::RadiusKm => (
                0.0,
                MAX_CITY_RADIUS_KM,
                "a disk radius in km, not negative (0 = point city)",
            ),
            Column::AltitudeKm => (-0.5, 6.0, "city ground from -0.5 to 6 km above sea level"),
            Column::LumensPerPerson => (0.0, 1.0e6, "lumens per person"),
            Column::Name | Column::Country => return None,
        };
        (!(min..=max).contains(&v)).then(|| format!("{v} is out of range [{min}, {max}]: {why}"))
    }
}

/// Problems of one file, listed up to [`MAX_LISTED_PROBLEMS`] and counted beyond.
struct Problems {
    file: String,
    listed: Vec<Problem>,
    more: usize,
}

impl Problems {
    fn new(file: &str) -> Self {
        Problems {
            file: file.to_string(),
            listed: Vec::new(),
            more: 0,
        }
    }

    fn push(&mut self, line: Option<usize>, key: &str, message: &str) {
        if self.listed.len() < MAX_LISTED_PROBLEMS {
            self.listed
                .push(Problem::new(&self.file, line, key, message));
        } else {
            self.more += 1;
        }
    }

    fn is_empty(&self) -> bool {
        self.listed.is_empty()
    }

    fn into_error(mut self) -> SceneError {
        if self.more > 0 {
            let message = format!("and {} more problems not listed", self.more);
            self.listed
                .push(Problem::new(&self.file, None, "", &message));
        }
        SceneError::Invalid {
            file: self.file,
            problems: self.listed,
        }
    }
}

/// Where each known column is in the header.
struct Header {
    columns: Vec<(Column, usize)>,
}

impl Header {
    fn read(record: &csv::StringRecord, line: Option<usize>, problems: &mut Problems) -> Header {
        let mut columns: Vec<(Column, usize)> = Vec::new();
        for (i, name) in record.iter().enumerate() {
            let label = format!("column {} ({})", i + 1, quote(name, MAX_QUOTED_CHARS));
            match Column::from_header(name) {
                Some(c) if columns.iter().any(|(d, _)| *d == c) => {
                    problems.push(line, &label, &format!("a second `{}` column", c.key()))
                }
                Some(c) => columns.push((c, i)),
                None => problems.push(
                    line,
                    &label,
                    &format!("unknown column (expected: {})", Column::ACCEPTED),
                ),
            }
        }
        for c in Column::REQUIRED {
            if !columns.iter().any(|(d, _)| *d == c) {
                problems.push(line, c.key(), "missing required column");
            }
        }
        Header { columns }
    }

    fn index(&self, column: Column) -> Option<usize> {
        self.columns
            .iter()
            .find(|(c, _)| *c == column)
            .map(|(_, i)| *i)
    }
}

/// One row's cells, looked up by column, with the row's problems.
struct Row<'r> {
    record: &'r csv::StringRecord,
    header: &'r Header,
    line: Option<usize>,
}

impl Row<'_> {
    fn label(&self, column: Column) -> String {
        match self.header.index(column) {
            Some(i) => format!("{} (column {})", column.key(), i + 1),
            None => column.key().to_string(),
        }
    }

    /// The cell of `column`: `None` where the column or the cell is empty.
    fn text(&self, column: Column) -> Option<&str> {
        let i = self.header.index(column)?;
        self.record.get(i).filter(|s| !s.is_empty())
    }

    fn required_text(&self, column: Column, problems: &mut Problems) -> Option<&str> {
        let text = self.text(column);
        if text.is_none() {
            let why = match self.header.index(column) {
                Some(i) if i >= self.record.len() => format!(
                    "missing: the row has {} fields, the header {}",
                    self.record.len(),
                    self.header.columns.len().max(i + 1)
                ),
                _ => "missing value (required)".to_string(),
            };
            problems.push(self.line, &self.label(column), &why);
        }
        text
    }

    /// A number in range; `Err` (already reported) when the cell is bad.
    fn number(&self, column: Column, problems: &mut Problems) -> Result<Option<f64>, ()> {
        let Some(text) = self.text(column) else {
            return Ok(None);
        };
        match checked_number(text, column) {
            Ok(v) => Ok(Some(v)),
            Err(why) => {
                problems.push(self.line, &self.label(column), &why);
                Err(())
            }
        }
    }

    fn required_number(&self, column: Column, problems: &mut Problems) -> Option<f64> {
        let text = self.required_text(column, problems)?;
        match checked_number(text, column) {
            Ok(v) => Some(v),
            Err(why) => {
                problems.push(self.line, &self.label(column), &why);
                None
            }
        }
    }
}

/// `text` as a finite number in `column`'s range, or why not.
fn checked_number(text: &str, column: Column) -> Result<f64, String> {
    let v: f64 = text
        .parse()
        .map_err(|_| format!("`{}` is not a number", quote(text, MAX_QUOTED_CHARS)))?;
    if !v.is_finite() {
        return Err(format!(
            "must be finite, found {}",
            quote(text, MAX_QUOTED_CHARS)
        ));
    }
    column.check(v).map_or(Ok(v), Err)
}

/// The fields of one city, checked.
struct CityFields {
    name: String,
    at: GeoPoint,
    population: f64,
    radius_km: Option<f64>,
    altitude_km: Option<f64>,
    lumens_per_person: Option<f64>,
}

impl CityFields {
    fn into_city(self, law: RadiusLaw) -> City {
        City {
            name: self.name,
            position: CityPosition::Geographic {
                latitude_deg: self.at.latitude_deg,
                longitude_deg: self.at.longitude_deg,
            },
            altitude_km: self.altitude_km.unwrap_or(0.0),
            output: CityOutput::Population {
                population: self.population,
            },
            radius_km: self
                .radius_km
                .unwrap_or_else(|| law.radius_km(self.population)),
            lumens_per_person: self.lumens_per_person,
            f: None,
            g: None,
            lamp: None,
        }
    }
}

fn csv_row(row: &Row, problems: &mut Problems) -> Option<CityFields> {
    let name = row.required_text(Column::Name, problems);
    let lat = row.required_number(Column::Latitude, problems);
    let lon = row.required_number(Column::Longitude, problems);
    let population = row.required_number(Column::Population, problems);
    let radius = row.number(Column::RadiusKm, problems);
    let altitude = row.number(Column::AltitudeKm, problems);
    let lumens = row.number(Column::LumensPerPerson, problems);
    Some(CityFields {
        name: name?.to_string(),
        at: GeoPoint::new(lat?, lon?),
        population: population?,
        radius_km: radius.ok()?,
        altitude_km: altitude.ok()?,
        lumens_per_person: lumens.ok()?,
    })
}

/// Read a cities CSV from `input` (named `file` in errors): a header row of column names, then
/// one city a row. Every row is checked; the cities whose position passes `keep` are returned.
pub fn read_csv<R: Read>(
    input: R,
    file: &str,
    law: RadiusLaw,
    keep: &dyn Fn(GeoPoint) -> bool,
) -> Result<Vec<City>, SceneError> {
    let mut problems = Problems::new(file);
    let input = match past_byte_order_mark(input) {
        Ok(input) => input,
        Err(why) => {
            problems.push(Some(1), "", &why);
            return Err(problems.into_error());
        }
    };
    let mut reader = csv::ReaderBuilder::new()
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(LineCounting::new(input));
    let header = match reader.headers() {
        Ok(h) => {
            let h = h.clone();
            let line = record_line(&mut reader, h.position());
            Header::read(&h, line, &mut problems)
        }
        Err(e) => {
            let line = record_line(&mut reader, e.position());
            problems.push(
                line,
                "",
                &format!("cannot read the header: {}", csv_error(&e)),
            );
            return Err(problems.into_error());
        }
    };
    if !problems.is_empty() {
        return Err(problems.into_error());
    }
    let mut cities = Vec::new();
    let mut record = csv::StringRecord::new();
    loop {
        match reader.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {
                let line = record_line(&mut reader, record.position());
                let row = Row {
                    record: &record,
                    header: &header,
                    line,
                };
                if let Some(fields) = csv_row(&row, &mut problems)
                    && keep(fields.at)
                {
                    cities.push(fields.into_city(law));
                }
            }
            Err(e) => {
                let line = record_line(&mut reader, e.position());
                problems.push(line, "", &csv_error(&e));
                // An I/O error does not move the reader on: reading again would repeat it.
                if matches!(e.kind(), csv::ErrorKind::Io(_)) {
                    break;
                }
            }
        }
    }
    if problems.is_empty() {
        Ok(cities)
    } else {
        Err(problems.into_error())
    }
}

/// What is wrong, without the csv crate's line (see [`LineBreaks`]).
fn csv_error(e: &csv::Error) -> String {
    match e.kind() {
        csv::ErrorKind::Utf8 { err, .. } => format!(
            "not UTF-8 text (in field {}): save the file as UTF-8",
            err.field() + 1
        ),
        _ => e.to_string(),
    }
}

/// The line of the record (or the error) the csv crate places at `position`.
fn record_line<R: Read>(
    reader: &mut csv::Reader<LineCounting<R>>,
    position: Option<&csv::Position>,
) -> Option<usize> {
    position.map(|p| reader.get_mut().breaks.record_line(p.byte()))
}

/// The line breaks of a CSV, for the line each record starts on. The csv crate's own count starts
/// a record where the last one ended: before the LF of a CRLF (every line of a file from Windows
/// one too low), before blank lines, and it counts no lone CR (a file of CR line ends is all on
/// line 1).
struct LineBreaks {
    /// The offset and the byte of each CR and LF read and not yet passed, in order.
    ahead: std::collections::VecDeque<(u64, u8)>,
    /// The line of the first byte not yet passed.
    line: usize,
}

impl LineBreaks {
    /// The line of the record the csv crate says starts at byte `offset`: of its first byte that
    /// ends no line. Offsets come in order.
    fn record_line(&mut self, offset: u64) -> usize {
        let mut start = offset;
        while let Some(&(at, byte)) = self.ahead.front() {
            if at > start {
                break;
            }
            self.ahead.pop_front();
            // A CR and the LF after it end one line.
            let cr_of_crlf = byte == b'\r'
                && self
                    .ahead
                    .front()
                    .is_some_and(|&(next, b)| next == at + 1 && b == b'\n');
            if !cr_of_crlf {
                self.line += 1;
            }
            if at == start {
                start += 1;
            }
        }
        self.line
    }
}

/// A reader that notes where the line breaks are, for [`LineBreaks`].
struct LineCounting<R> {
    inner: R,
    offset: u64,
    breaks: LineBreaks,
}

impl<R> LineCounting<R> {
    fn new(inner: R) -> Self {
        LineCounting {
            inner,
            offset: 0,
            breaks: LineBreaks {
                ahead: std::collections::VecDeque::new(),
                line: 1,
            },
        }
    }
}

impl<R: Read> Read for LineCounting<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        for (i, &b) in buf[..n].iter().enumerate() {
            if b == b'\n' || b == b'\r' {
                self.breaks.ahead.push_back((self.offset + i as u64, b));
            }
        }
        self.offset += n as u64;
        Ok(n)
    }
}

/// Read GeoJSON (a FeatureCollection of Point features, or one Feature) from `text` (named `file`
/// in errors). Coordinates are [longitude, latitude] (RFC 7946); the properties are the keys of a
/// `[[city]]` table: `name` and `population` required, `radius_km`, `altitude_km` and
/// `lumens_per_person` optional, any others ignored (GIS files carry many). GeoJSON has no rows:
/// a bad feature is named by its index (`features[3].population`); a syntax error by its line.
pub fn read_geojson(
    text: &str,
    file: &str,
    law: RadiusLaw,
    keep: &dyn Fn(GeoPoint) -> bool,
) -> Result<Vec<City>, SceneError> {
    let mut problems = Problems::new(file);
    // A byte order mark is not JSON, and editors on Windows write one (RFC 8259 8.1 lets a
    // reader ignore it).
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let features = match text.parse::<geojson::GeoJson>() {
        Ok(geojson::GeoJson::FeatureCollection(fc)) => fc.features,
        Ok(geojson::GeoJson::Feature(f)) => vec![f],
        Ok(geojson::GeoJson::Geometry(_)) => {
            problems.push(
                None,
                "",
                "a bare geometry has no name or population: give Features with properties",
            );
            return Err(problems.into_error());
        }
        Err(e) => {
            let line = match &e {
                geojson::Error::MalformedGeoJson(j) => Some(j.line()),
                _ => None,
            };
            let why = e.to_string();
            problems.push(
                line,
                "",
                &format!("not GeoJSON: {}", quote(&why, MAX_MESSAGE_CHARS)),
            );
            return Err(problems.into_error());
        }
    };
    let mut cities = Vec::new();
    for (i, feature) in features.iter().enumerate() {
        if let Some(fields) = geojson_feature(feature, &format!("features[{i}]"), &mut problems)
            && keep(fields.at)
        {
            cities.push(fields.into_city(law));
        }
    }
    if problems.is_empty() {
        Ok(cities)
    } else {
        Err(problems.into_error())
    }
}

fn geojson_feature(
    feature: &geojson::Feature,
    path: &str,
    problems: &mut Problems,
) -> Option<CityFields> {
    let at = geojson_point(feature, path, problems);
    let empty = geojson::JsonObject::new();
    let props = feature.properties.as_ref().unwrap_or(&empty);
    let name = match props.get("name") {
        Some(geojson::JsonValue::String(s)) if !s.trim().is_empty() => Some(s.trim().to_string()),
        Some(_) => {
            problems.push(None, &format!("{path}.name"), "must be a non-empty string");
            None
        }
        None => {
            problems.push(None, &format!("{path}.name"), "missing required property");
            None
        }
    };
    let number = |column: Column, problems: &mut Problems| -> Result<Option<f64>, ()> {
        let key = format!("{path}.{}", column.key());
        match props.get(column.key()) {
            None | Some(geojson::JsonValue::Null) => Ok(None),
            Some(geojson::JsonValue::Number(n)) => {
                let text = n.to_string();
                checked_number(&text, column).map(Some).map_err(|why| {
                    problems.push(None, &key, &why);
                })
            }
            Some(other) => {
                let found = other.to_string();
                let found = quote(&found, MAX_QUOTED_CHARS);
                problems.push(None, &key, &format!("must be a number, found {found}"));
                Err(())
            }
        }
    };
    let population = number(Column::Population, problems);
    let radius = number(Column::RadiusKm, problems);
    let altitude = number(Column::AltitudeKm, problems);
    let lumens = number(Column::LumensPerPerson, problems);
    let population = match population {
        Ok(Some(p)) => Some(p),
        Ok(None) => {
            problems.push(
                None,
                &format!("{path}.population"),
                "missing required property",
            );
            None
        }
        Err(()) => None,
    };
    Some(CityFields {
        name: name?,
        at: at?,
        population: population?,
        radius_km: radius.ok()?,
        altitude_km: altitude.ok()?,
        lumens_per_person: lumens.ok()?,
    })
}

fn geojson_point(
    feature: &geojson::Feature,
    path: &str,
    problems: &mut Problems,
) -> Option<GeoPoint> {
    let key = format!("{path}.geometry");
    let Some(geometry) = &feature.geometry else {
        problems.push(None, &key, "missing: a city needs a Point geometry");
        return None;
    };
    let geojson::GeometryValue::Point { coordinates } = &geometry.value else {
        problems.push(
            None,
            &key,
            "must be a Point (a city is placed at one position)",
        );
        return None;
    };
    let c = coordinates.as_slice();
    if c.len() < 2 {
        problems.push(None, &key, "a Point needs [longitude, latitude]");
        return None;
    }
    let (lon, lat) = (c[0], c[1]);
    let mut ok = true;
    for (why, name) in [
        (geo::check_latitude(lat), "latitude (coordinates[1])"),
        (geo::check_longitude(lon), "longitude (coordinates[0])"),
    ] {
        if let Some(why) = why {
            problems.push(None, &format!("{key}.{name}"), &why);
            ok = false;
        }
    }
    ok.then(|| GeoPoint::new(lat, lon))
}

//! Output files, each written whole or not at all ([`write_atomically`]: a temporary file beside
//! the destination, renamed into place): OpenEXR with 32-bit float luminance, the product's output. Pictures (the
//! false-colour PNG, its legend and font) are the `skyglow-output` crate's.

use crate::error::OutputError;
pub use crate::files::write_atomically;
use crate::render::Image;
use std::io::Write;
use std::path::Path;

/// Refuse an image whose size does not match its pixels (or that has none), naming `path`.
pub fn check_image(path: &Path, image: &Image) -> Result<(), OutputError> {
    let n = image.width * image.height;
    if n == 0 || image.luminance_cd_m2.len() != n || image.in_sky.len() != n {
        return Err(OutputError::BadImage {
            path: path.display().to_string(),
            message: format!(
                "{}x{} image with {} values",
                image.width,
                image.height,
                image.luminance_cd_m2.len()
            ),
        });
    }
    Ok(())
}

/// `s` as EXR text: its UTF-8 bytes, as OpenEXR's own library reads and writes string
/// attributes (the exr crate's `Text` is bytes; its `From<&str>` takes Latin-1 alone).
fn exr_text(s: &str) -> exr::prelude::Text {
    exr::prelude::Text::from_slice_unchecked(s.as_bytes())
}

/// The text attributes of the EXR at `path` (its first layer's and the file's), by name, read as
/// UTF-8 (any byte that is not becomes U+FFFD): what [`write_exr`] wrote, `skyglow.plan` and the
/// others, names in any script included.
pub fn read_exr_text_attributes(
    path: &Path,
) -> Result<std::collections::BTreeMap<String, String>, OutputError> {
    use exr::prelude::*;
    let fail = |message: String| OutputError::Read {
        path: path.display().to_string(),
        message,
    };
    let meta = MetaData::read_from_file(path, false).map_err(|e| fail(e.to_string()))?;
    let text = |t: &Text| String::from_utf8_lossy(t.bytes()).into_owned();
    let mut out = std::collections::BTreeMap::new();
    for header in &meta.headers {
        let attributes = header.own_attributes.other.iter();
        for (name, value) in attributes.chain(header.shared_attributes.other.iter()) {
            if let AttributeValue::Text(value) = value {
                out.insert(text(name), text(value));
            }
        }
        if let Some(comments) = &header.own_attributes.comments {
            out.insert("comments".to_string(), text(comments));
        }
    }
    Ok(out)
}

/// Write `image` as an OpenEXR file: channel `Y` is the luminance in cd/m² (32-bit float) and
/// channel `A` is 1 for sky pixels and 0 below the horizon. `attributes` become text attributes of
/// the file (the method, the scene, the units, the plan ...).
pub fn write_exr(
    path: &Path,
    image: &Image,
    attributes: &[(&str, String)],
) -> Result<(), OutputError> {
    write_exr_with_channels(path, image, &[], attributes)
}

/// [`write_exr`] with more float channels beside `Y` and `A` (for example `natural.Y` and
/// `total.Y`, in cd/m², when the natural sky is added), each of the image's size.
pub fn write_exr_with_channels(
    path: &Path,
    image: &Image,
    extra: &[(&str, Vec<f32>)],
    attributes: &[(&str, String)],
) -> Result<(), OutputError> {
    use exr::prelude::*;
    check_image(path, image)?;
    if let Some((name, _)) = extra
        .iter()
        .find(|(_, v)| v.len() != image.luminance_cd_m2.len())
    {
        return Err(OutputError::BadImage {
            path: path.display().to_string(),
            message: format!("channel {name} is not of the image's size"),
        });
    }
    let size = (image.width, image.height);
    let y = AnyChannel::new("Y", FlatSamples::F32(image.luminance_cd_m2.clone()));
    let alpha: Vec<f32> = image
        .in_sky
        .iter()
        .map(|&s| if s { 1.0 } else { 0.0 })
        .collect();
    let a = AnyChannel::new("A", FlatSamples::F32(alpha));
    let mut channels = vec![y, a];
    for (name, values) in extra {
        channels.push(AnyChannel::new(
            exr_text(name),
            FlatSamples::F32(values.clone()),
        ));
    }
    let mut layer_attributes = LayerAttributes::named("skyglow");
    layer_attributes.comments = Some(exr_text(
        "artificial sky luminance (Garstang model); Y in cd/m2, A = 1 above the horizon",
    ));
    for (name, value) in attributes {
        layer_attributes.other.insert(
            exr_text(&format!("skyglow.{name}")),
            AttributeValue::Text(exr_text(value)),
        );
    }
    let layer = Layer::new(
        size,
        layer_attributes,
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(SmallVec::from_vec(channels)),
    );
    let file = Image::from_layer(layer);
    write_atomically(path, |w| {
        let mut cursor = std::io::Cursor::new(Vec::new());
        file.write()
            .to_buffered(&mut cursor)
            .map_err(|e| e.to_string())?;
        w.write_all(cursor.get_ref()).map_err(|e| e.to_string())
    })
}

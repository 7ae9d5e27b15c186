//! ROS map_server map files: a YAML file (`image`, `resolution`, `origin`, `negate`,
//! `occupied_thresh`, `free_thresh`, `mode`) and its image beside it (PGM or PNG; RGB
//! averaged, alpha ignored, 16-bit scaled to 8 as map_server scales by maxval). YAML 1.2, as
//! map_server's reader: `1e-3` is a number. Every refusal names the file and the field.
//!
//! ```no_run
//! use nonholo::plan::{load_map, plan_path};
//! let grid = load_map(std::path::Path::new("map.yaml"))?;
//! let path = plan_path(&grid, [1.0, 1.0, 0.0], [14.0, 8.0, 0.0], 0.25)?; // A* and smoothing
//! # Ok::<(), nonholo::Error>(())
//! ```

use std::path::Path;

use image::{DynamicImage, ImageReader};
use yaml_rust2::parser::{Event, MarkedEventReceiver, Parser};
use yaml_rust2::scanner::Marker;
use yaml_rust2::{Yaml, YamlLoader};

use super::{OccupancyGrid, Thresholds};
use crate::error::{Error, Result};
use crate::geometry::Pose;

/// The fields of a map_server YAML file.
pub const FIELDS: [&str; 7] = ["image", "mode", "resolution", "origin", "negate", "occupied_thresh", "free_thresh"];
/// A map's YAML is a few lines; a larger file is refused before it is parsed \[bytes\].
pub const MAX_YAML_BYTES: u64 = 1 << 16;

/// The grid of the map_server YAML file at `path` and its image.
pub fn load_map(path: &Path) -> Result<OccupancyGrid> {
    let file = path.display();
    let fail = |message: String| Error::File(format!("{file}: {message}"));
    if !path.is_file() {
        return Err(Error::File(format!("map file '{file}' does not exist")));
    }
    let bytes = path.metadata().map(|m| m.len()).unwrap_or(0);
    if bytes > MAX_YAML_BYTES {
        return Err(fail(format!("{bytes} bytes is too large for a map file (at most {MAX_YAML_BYTES})")));
    }
    let raw = std::fs::read(path).map_err(|e| fail(format!("cannot be read ({e})")))?;
    let text =
        String::from_utf8(raw).map_err(|e| fail(format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to())))?;
    let meta = parse(&text).map_err(fail)?;
    let field = |name: &str| meta.iter().find(|(k, _)| k == name).map(|(_, v)| v);
    let required =
        |name: &str, allowed: &str| field(name).ok_or_else(|| fail(format!("missing field '{name}' ({allowed})")));
    let Yaml::String(image_name) = required("image", "an image file name")? else {
        return Err(fail(format!("image={} must be an image file name", show(field("image").unwrap_or(&Yaml::Null)))));
    };
    let resolution = required("resolution", "a number of metres per cell")?;
    let resolution = number(resolution)
        .ok_or_else(|| fail(format!("resolution={} must be a finite number of metres per cell", show(resolution))))?;
    let origin = required("origin", "[x, y, yaw]")?;
    let origin = match origin {
        Yaml::Array(values) if values.len() == 3 => {
            let xyz: Vec<Option<f64>> = values.iter().map(number).collect();
            if values.iter().any(|v| !matches!(v, Yaml::Integer(_) | Yaml::Real(_))) {
                return Err(fail(format!("origin={} must be [x, y, yaw]", show(origin))));
            }
            match xyz[..] {
                [Some(x), Some(y), Some(yaw)] => Pose::new(x, y, yaw),
                _ => return Err(fail(format!("origin={} must be [x, y, yaw] of finite numbers", show(origin)))),
            }
        }
        _ => return Err(fail(format!("origin={} must be [x, y, yaw]", show(origin)))),
    };
    if let Some(mode) = field("mode") {
        if mode != &Yaml::String("trinary".into()) {
            return Err(fail(format!("mode={} is not supported; allowed: 'trinary'", show(mode))));
        }
    }
    let threshold = |name: &str, default: f64| match field(name) {
        None => Ok(default),
        Some(value) => number(value).ok_or_else(|| fail(format!("{name}={} must be a number in [0, 1]", show(value)))),
    };
    let (occupied, free) = (threshold("occupied_thresh", 0.65)?, threshold("free_thresh", 0.196)?);
    let negate = match field("negate") {
        None | Some(Yaml::Integer(0) | Yaml::Boolean(false)) => false,
        Some(Yaml::Integer(1) | Yaml::Boolean(true)) => true,
        Some(value) => return Err(fail(format!("negate={} must be 0 or 1", show(value)))),
    };
    let image_path = path.parent().unwrap_or(Path::new(".")).join(image_name);
    if !image_path.is_file() {
        return Err(fail(format!("image '{image_name}' does not exist next to it")));
    }
    let cannot = |e: String| fail(format!("image '{image_name}' cannot be read ({})", short(&e, 200)));
    let image = ImageReader::open(&image_path)
        .map_err(|e| cannot(e.to_string()))?
        .with_guessed_format()
        .map_err(|e| cannot(e.to_string()))?
        .decode()
        .map_err(|e| cannot(e.to_string()))?;
    let (width, height) = (image.width() as usize, image.height() as usize);
    let (pixels, channels) = match image {
        DynamicImage::ImageLuma8(_)
        | DynamicImage::ImageLumaA8(_)
        | DynamicImage::ImageLuma16(_)
        | DynamicImage::ImageLumaA16(_) => (image.to_luma8().into_raw(), 1),
        other => (other.to_rgb8().into_raw(), 3),
    };
    OccupancyGrid::from_image(
        &pixels,
        width,
        height,
        channels,
        resolution,
        origin,
        Thresholds { occupied, free, negate },
    )
    .map_err(|e| fail(e.to_string()))
}

/// The top-level fields of a map YAML, in order; aliases are refused (nested, a few hundred
/// bytes of them expand to gigabytes).
fn parse(text: &str) -> std::result::Result<Vec<(String, Yaml)>, String> {
    struct Aliases(Option<usize>);
    impl MarkedEventReceiver for Aliases {
        fn on_event(&mut self, event: Event, mark: Marker) {
            if matches!(event, Event::Alias(_)) && self.0.is_none() {
                self.0 = Some(mark.line());
            }
        }
    }
    let invalid = |e: yaml_rust2::ScanError| format!("not valid YAML ({})", short(&e.to_string(), 200));
    let mut aliases = Aliases(None);
    Parser::new_from_str(text).load(&mut aliases, true).map_err(invalid)?;
    if let Some(line) = aliases.0 {
        return Err(format!("not valid YAML (aliases (*name) are not allowed in a map file (line {line}))"));
    }
    let documents = YamlLoader::load_from_str(text).map_err(invalid)?;
    let expected = || format!("expected a mapping with {}", ["image", "resolution", "origin"].join(", "));
    let Some(Yaml::Hash(fields)) = documents.into_iter().next() else { return Err(expected()) };
    fields
        .into_iter()
        .map(|(key, value)| match key {
            Yaml::String(name) if FIELDS.contains(&name.as_str()) => Ok((name, value)),
            other => Err(format!("unknown field '{}'; allowed: {}", short(&scalar(&other), 60), FIELDS.join(", "))),
        })
        .collect()
}

/// A YAML number as a finite float (None otherwise).
fn number(value: &Yaml) -> Option<f64> {
    let x = match value {
        Yaml::Integer(i) => *i as f64,
        Yaml::Real(text) => text.parse::<f64>().ok()?,
        _ => return None,
    };
    x.is_finite().then_some(x)
}

fn scalar(value: &Yaml) -> String {
    match value {
        Yaml::Real(text) | Yaml::String(text) => text.clone(),
        Yaml::Integer(i) => i.to_string(),
        Yaml::Boolean(b) => b.to_string(),
        Yaml::Null => "null".into(),
        other => show(other),
    }
}

/// A value as YAML's flow style writes it, cut to 60 characters.
fn show(value: &Yaml) -> String {
    let text = match value {
        Yaml::String(text) => format!("'{text}'"),
        Yaml::Array(items) => format!("[{}]", items.iter().map(show).collect::<Vec<_>>().join(", ")),
        Yaml::Hash(fields) => {
            format!(
                "{{{}}}",
                fields.iter().map(|(k, v)| format!("{}: {}", scalar(k), show(v))).collect::<Vec<_>>().join(", ")
            )
        }
        other => scalar(other),
    };
    short(&text, 60)
}

/// `text` if within `limit` characters, else its first `limit` − 3 and "...".
fn short(text: &str, limit: usize) -> String {
    if text.chars().count() <= limit {
        text.to_string()
    } else {
        format!("{}...", text.chars().take(limit - 3).collect::<String>())
    }
}

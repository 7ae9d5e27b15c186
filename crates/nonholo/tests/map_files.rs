//! map_server files from Rust: nav2's test map gives nav2's expected grid, written images are
//! classified by the thresholds' closed form (8- and 16-bit, negated, a rotated origin), and
//! a bad file is refused naming the file and the field.

use std::path::{Path, PathBuf};

use nonholo::plan::{load_map, Occupancy};
use nonholo::Error;

fn shared_maps() -> Option<PathBuf> {
    let maps = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/maps");
    maps.is_dir().then_some(maps)
}

fn folder(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("nonholo-map-files-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write(dir: &Path, yaml: &str, image: &[u8]) -> PathBuf {
    std::fs::write(dir.join("m.pgm"), image).unwrap();
    std::fs::write(dir.join("m.yaml"), yaml).unwrap();
    dir.join("m.yaml")
}

fn codes(grid: &nonholo::plan::OccupancyGrid) -> Vec<i8> {
    grid.cells()
        .iter()
        .map(|c| match c {
            Occupancy::Free => 0,
            Occupancy::Occupied => 100,
            Occupancy::Unknown => -1,
        })
        .collect()
}

#[test]
fn nav2s_test_map_gives_nav2s_expected_grid() {
    let Some(maps) = shared_maps() else {
        eprintln!("../shared/data/maps is absent: skipped");
        return;
    };
    let dir = maps.join("nav2_map_server_testmap");
    let expected: Vec<i8> = std::fs::read_to_string(dir.join("expected_occupancy.txt"))
        .unwrap()
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .flat_map(|l| l.split_whitespace().map(|v| v.parse::<i8>().unwrap()).collect::<Vec<_>>())
        .collect();
    for image in ["testmap.png", "testmap.pgm"] {
        let text = std::fs::read_to_string(dir.join("testmap.yaml")).unwrap();
        let text = text.replace("\"testmap.png\"", &format!("\"{}\"", dir.join(image).display()));
        let out = folder(image);
        std::fs::write(out.join("testmap.yaml"), text).unwrap();
        let grid = load_map(&out.join("testmap.yaml")).unwrap();
        assert_eq!(codes(&grid), expected, "{image}");
        assert_eq!((grid.resolution(), grid.origin().theta), (0.1, 1.0));
    }
}

/// map_server's trinary rule, written out: p = (255 − v)/255 (v/255 negated); occupied at
/// p ≥ occupied_thresh, free at p ≤ free_thresh, unknown between; image rows top first.
fn classified(pixels: &[u8], width: usize, negate: bool) -> Vec<i8> {
    let height = pixels.len() / width;
    (0..height)
        .rev()
        .flat_map(|row| pixels[row * width..(row + 1) * width].to_vec())
        .map(|v| {
            let p = if negate { f64::from(v) / 255.0 } else { (255.0 - f64::from(v)) / 255.0 };
            if p >= 0.65 {
                100
            } else if p <= 0.196 {
                0
            } else {
                -1
            }
        })
        .collect()
}

#[test]
fn written_images_are_classified_by_the_thresholds() {
    let pixels: Vec<u8> = (0..=255u8).step_by(5).collect(); // 52 grey levels, 4 rows of 13
    let dir = folder("grey");
    for negate in [0, 1] {
        let yaml = format!("image: m.pgm\nresolution: 0.25\norigin: [1.5, -2, 0.3]\nnegate: {negate}\n");
        let mut image = b"P5\n13 4\n255\n".to_vec();
        image.extend(&pixels);
        let grid = load_map(&write(&dir, &yaml, &image)).unwrap();
        assert_eq!(codes(&grid), classified(&pixels, 13, negate == 1));
        let o = grid.origin();
        assert_eq!((o.x, o.y, o.theta, grid.width(), grid.height()), (1.5, -2.0, 0.3, 13, 4));
    }
    // 16 bits (maxval 65535): scaled to 8 as map_server scales by maxval, v16 / 257 rounded.
    let wide: Vec<u16> = pixels.iter().map(|&v| u16::from(v) * 257).collect();
    let mut image = b"P5\n13 4\n65535\n".to_vec();
    image.extend(wide.iter().flat_map(|v| v.to_be_bytes()));
    let grid = load_map(&write(&dir, "image: m.pgm\nresolution: 1e-1\norigin: [0, 0, 0]\n", &image)).unwrap();
    assert_eq!(codes(&grid), classified(&pixels, 13, false));
    assert_eq!(grid.resolution(), 0.1, "YAML 1.2: 1e-1 is a number");
}

#[test]
fn a_bad_map_file_is_refused_naming_the_file_and_the_field() {
    let dir = folder("bad");
    let image = b"P5\n2 1\n255\n\x00\xff".to_vec();
    let good = "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n";
    let cases = [
        (good.replace("resolution: 0.05\n", ""), "missing field 'resolution' (a number of metres per cell)"),
        (good.replace("[0, 0, 0]", "[0, 0]"), "origin=[0, 0] must be [x, y, yaw]"),
        (good.replace("[0, 0, 0]", "[0, .nan, 0]"), "origin=[0, .nan, 0] must be [x, y, yaw] of finite numbers"),
        (good.replace("0.05", "-0.05"), "resolution=-0.05 must be > 0 [m]"),
        (good.replace("m.pgm", "gone.pgm"), "image 'gone.pgm' does not exist next to it"),
        (format!("{good}negate: 2\n"), "negate=2 must be 0 or 1"),
        (format!("{good}mode: scale\n"), "mode='scale' is not supported; allowed: 'trinary'"),
        (format!("{good}colour: red\n"), "unknown field 'colour'; allowed: image, mode, resolution, origin, negate"),
        (format!("{good}free_thresh: 0.9\n"), "free_thresh=0.9 must be <= occupied_thresh=0.65"),
        ("a: &x [1]\nb: *x\n".to_string(), "aliases (*name) are not allowed in a map file (line 2)"),
        ("[1, 2]\n".to_string(), "expected a mapping with image, resolution, origin"),
        ("image: [unclosed\n".to_string(), "not valid YAML"),
    ];
    for (yaml, message) in cases {
        let path = write(&dir, &yaml, &image);
        match load_map(&path) {
            Err(Error::File(text)) => {
                assert!(text.starts_with(&format!("{}: ", path.display())), "{text}");
                assert!(text.contains(message), "{text} does not say {message}");
            }
            other => panic!("{yaml:?} gave {other:?}"),
        }
    }
    let missing = dir.join("nope.yaml");
    assert_eq!(load_map(&missing), Err(Error::File(format!("map file '{}' does not exist", missing.display()))));
}

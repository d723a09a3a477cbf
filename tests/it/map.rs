//! `vvl map`: the operating map's CSV, and its heat-map PNG checked as an image (size,
//! not blank, axes drawn, the points where a switch fails marked).

use crate::common::{tempdir, vvl};

/// The PNG's width, height and RGB pixels.
fn decode(path: &std::path::Path) -> (usize, usize, Vec<u8>) {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width as usize, info.height as usize, buf)
}

#[test]
fn the_operating_map_gives_a_csv_and_a_heat_map_with_axes_and_failures_marked() {
    let dir = tempdir();
    let (csv, png, rrd) = (
        dir.path().join("map.csv"),
        dir.path().join("map.png"),
        dir.path().join("map.rrd"),
    );
    let r = vvl([
        "map",
        "scenes/reference.json",
        "--quiet",
        "--set",
        "load.model=\"table\"",
        "--set",
        "sim.t_end_s=2.4",
        "--pressure-mpa",
        "0.06..0.2:3",
        "--rpm",
        "1000,6000",
        "--out",
        csv.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
        "--rrd",
        rrd.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let mut rdr = ::csv::Reader::from_path(&csv).unwrap();
    let head: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        head[5..],
        ["sw1_low_middle_response_s", "sw2_middle_high_response_s"]
    );
    let rows: Vec<::csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 6, "3 pressures × 2 speeds");
    // At 0.06 MPa the step against the load does not arrive; at 0.2 MPa every one does,
    // faster than at 0.13.
    let at = |p: &str, n: &str| {
        rows.iter()
            .find(|r| &r[0] == p && &r[1] == n)
            .unwrap_or_else(|| panic!("{p} MPa {n} rpm"))
            .clone()
    };
    assert_eq!(&at("0.06", "1e3")[6], "", "middle → high at 0.06 MPa");
    let fast: f64 = at("0.2", "1e3")[5].parse().unwrap();
    let slow: f64 = at("0.13", "1e3")[5].parse().unwrap();
    assert!(fast < slow, "{fast} vs {slow}");
    // The picture: two panels and a colour bar.
    let (w, h, px) = decode(&png);
    assert!(w > 900 && h > 300, "{w}×{h}");
    let pixel = |x: usize, y: usize| {
        let i = 3 * (y * w + x);
        [px[i], px[i + 1], px[i + 2]]
    };
    let distinct: std::collections::BTreeSet<[u8; 3]> = (0..h)
        .step_by(3)
        .flat_map(|y| (0..w).step_by(3).map(move |x| (x, y)))
        .map(|(x, y)| pixel(x, y))
        .collect();
    assert!(
        distinct.len() > 20,
        "a blank picture: {} colours",
        distinct.len()
    );
    // The first panel's axes: a dark vertical line at its left edge and a dark
    // horizontal line at its bottom (the layout of record::heatmap: left margin 90 px,
    // top 100 px, panels 360 × 260).
    let dark = |c: [u8; 3]| c.iter().all(|&v| v < 60);
    assert!((110..350).all(|y| dark(pixel(90, y))), "no y axis");
    assert!((100..440).all(|x| dark(pixel(x, 360))), "no x axis");
    // The failed points crossed out in red.
    let red = px
        .chunks(3)
        .filter(|c| c[0] > 180 && c[1] < 40 && c[2] < 40)
        .count();
    assert!(red > 200, "no failure marked: {red} red pixels");
    assert!(std::fs::metadata(&rrd).unwrap().len() > 1000);
}

//! Height-map files: the ESRI grid's conventions, plain grids, exact round trips, bad input.

use proptest::prelude::*;
use rover_opt::terrain::{Heightmap, io};

use crate::util::{Dir, assert_one_line_error, exists};

#[test]
fn first_row_is_northernmost_and_corners_become_cell_centres() {
    let d = Dir::new();
    let p = d.write(
        "g.asc",
        "NCOLS 3\nnrows 2\nxllcorner 10\nyllcorner 20\ncellsize 0.5\nNODATA_value -9999\n1 2 3\n4 -9999 6\n",
    );
    let m = io::read_asc(&p).unwrap();
    assert_eq!((m.nx(), m.ny()), (3, 2));
    assert_eq!(m.origin(), (10.25, 20.25));
    // Row 0 of the map is the south row: the file's last line.
    assert_eq!(m.at(0, 0), 4.0);
    assert!(m.at(1, 0).is_nan());
    assert_eq!(m.at(2, 1), 3.0);
}

#[test]
fn centre_registration_and_gdal_non_square_cells_are_read() {
    let d = Dir::new();
    let p = d.write(
        "g.asc",
        "ncols 2\nnrows 2\nxllcenter 1\nyllcenter 2\ndx 0.1\ndy 0.2\n0 0\n0 1\n",
    );
    let m = io::read_asc(&p).unwrap();
    assert_eq!(m.origin(), (1.0, 2.0));
    assert_eq!((m.dx(), m.dy()), (0.1, 0.2));
    assert_eq!(m.at(1, 0), 1.0);
}

#[test]
fn plain_grids_take_whitespace_commas_and_comments() {
    let d = Dir::new();
    let p = d.write("g.csv", "# a scan\n1, 2,3\n4\t5 6 # trailing\n\n");
    let m = io::read_plain(&p, (0.01, 0.02)).unwrap();
    assert_eq!((m.nx(), m.ny(), m.dx(), m.dy()), (3, 2, 0.01, 0.02));
    assert_eq!(m.at(0, 0), 4.0);
    assert_eq!(m.at(2, 1), 3.0);
}

fn grids() -> impl Strategy<Value = Heightmap> {
    (
        2usize..9,
        2usize..9,
        1e-4f64..10.0,
        1e-4f64..10.0,
        -1e3f64..1e3,
    )
        .prop_flat_map(|(nx, ny, dx, dy, x0)| {
            prop::collection::vec(prop_oneof![9 => -1e3f64..1e3, 1 => Just(f64::NAN)], nx * ny)
                .prop_filter("not all NODATA", |z| z.iter().any(|v| !v.is_nan()))
                .prop_map(move |z| Heightmap::new(nx, ny, (dx, dy), (x0, -x0), z).unwrap())
        })
}

proptest! {
    #[test]
    fn writing_and_reading_an_asc_file_gives_back_the_same_samples(m in grids()) {
        let d = Dir::new();
        let p = d.path("m.asc");
        io::write_asc(&p, &m).unwrap();
        let back = io::read_asc(&p).unwrap();
        prop_assert_eq!((back.nx(), back.ny()), (m.nx(), m.ny()));
        prop_assert_eq!(back.dx().to_bits(), m.dx().to_bits());
        for (a, b) in m.samples().iter().zip(back.samples()) {
            prop_assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
        }
        let ((x0, _), (y0, _)) = m.bounds();
        let ((bx, _), (by, _)) = back.bounds();
        prop_assert!((x0 - bx).abs() <= 1e-9 * (1.0 + x0.abs()));
        prop_assert!((y0 - by).abs() <= 1e-9 * (1.0 + y0.abs()));
    }
}

/// Runs `terrain fit` on a file with `text` and expects a one-line error naming `needles`.
fn fit_fails(name: &str, text: &str, needles: &[&str]) {
    let d = Dir::new();
    d.write(name, text);
    let out = d.run(&["terrain", "fit", name, "--json", "--svg", "psd.svg"]);
    let mut all = vec![name];
    all.extend_from_slice(needles);
    assert_one_line_error(&out, &all);
    assert!(out.stdout.is_empty());
    assert!(!exists(&d.path("psd.svg")), "no figure may be left behind");
    assert_eq!(d.files(), vec![name.to_owned()]);
}

const HEAD: &str = "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 0.1\nNODATA_value -9999\n";

#[test]
fn an_empty_file_is_an_error() {
    fit_fails("empty.asc", "", &["empty"]);
}

#[test]
fn a_ragged_row_is_an_error_naming_its_line() {
    fit_fails(
        "r.asc",
        &format!("{HEAD}1 2 3\n4 5\n"),
        &[":8:", "2 values, expected 3"],
    );
}

#[test]
fn a_non_number_is_an_error_naming_line_and_column() {
    fit_fails(
        "n.asc",
        &format!("{HEAD}1 2 3\n4 x5 6\n"),
        &[":8:", "column 2", "`x5`"],
    );
}

#[test]
fn a_header_that_disagrees_with_the_data_is_an_error() {
    fit_fails(
        "h.asc",
        &format!("{HEAD}1 2 3\n"),
        &["nrows 2", "1 data rows"],
    );
    fit_fails(
        "w.asc",
        &format!("{HEAD}1 2 3 4\n1 2 3 4\n"),
        &[":7:", "4 values, expected 3"],
    );
}

#[test]
fn an_all_nodata_grid_is_an_error() {
    fit_fails(
        "a.asc",
        &format!("{HEAD}-9999 -9999 -9999\n-9999 -9999 -9999\n"),
        &["NODATA"],
    );
}

#[test]
fn unknown_or_bad_header_keys_are_errors_naming_the_line() {
    fit_fails(
        "k.asc",
        "ncols 3\nnrows 2\nfoo 1\n",
        &[":3:", "`foo`", "allowed"],
    );
    fit_fails(
        "c.asc",
        "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize -1\n1 2 3\n",
        &[":5:", "`cellsize`", "> 0"],
    );
    fit_fails(
        "m.asc",
        "ncols 3\nnrows 2\ncellsize 1\n1 2 3\n4 5 6\n",
        &["xllcorner"],
    );
}

#[test]
fn a_missing_file_is_an_error_naming_it() {
    let d = Dir::new();
    let out = d.run(&["terrain", "fit", "nowhere.asc"]);
    assert_one_line_error(&out, &["nowhere.asc"]);
}

#[test]
fn a_plain_grid_needs_its_spacing() {
    let d = Dir::new();
    d.write("g.txt", "1 2\n3 4\n");
    assert_one_line_error(&d.run(&["terrain", "fit", "g.txt"]), &["g.txt", "--dx"]);
    assert_one_line_error(
        &d.run(&["terrain", "fit", "g.txt", "--dx", "0", "--dy", "1"]),
        &["--dx", "> 0"],
    );
}

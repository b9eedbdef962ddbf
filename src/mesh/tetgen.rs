//! Meshing through TetGen (feature `tetgen`, Debian's libtet1.5-dev; AGPL-3.0+): a closed triangulated
//! surface to a quality tet mesh, or scattered points to their Delaunay tetrahedralization.
//!
//! TetGen keeps global state, asserts on flat input and reports an open surface as a success with no
//! tets. So every call is validated here first, serialised by a global lock, and checked afterwards; the
//! C++ shim (`ffi/`) turns TetGen's exceptions into status codes.

use crate::{Error, Result};
use std::sync::Mutex;

/// Quality bounds for surface meshing (TetGen's -q and -a switches).
#[derive(Debug, Clone, Copy, Default)]
pub struct MeshingOptions {
    /// Maximum radius-edge ratio (TetGen's default bound is 2.0; 1.414 is a common stricter choice).
    pub radius_edge: Option<f64>,
    /// Minimum dihedral angle in degrees (TetGen accepts up to about 18 reliably).
    pub min_dihedral: Option<f64>,
    /// Maximum tet volume.
    pub max_volume: Option<f64>,
}

#[derive(Debug, Clone)]
pub struct TetgenMesh {
    pub points: Vec<[f64; 3]>,
    /// 0-based, positively oriented.
    pub tets: Vec<[u32; 4]>,
    /// One Vec per input attribute, one value per output point (interpolated at new points).
    pub point_attributes: Vec<Vec<f64>>,
}

/// Whether this build links TetGen.
pub fn available() -> bool {
    cfg!(tetgen_linked)
}

/// Mesh the volume a closed, non-self-intersecting triangle surface encloses.
pub fn mesh_surface(points: &[[f64; 3]], triangles: &[[u32; 3]], options: &MeshingOptions) -> Result<TetgenMesh> {
    check_points(points, 4)?;
    if triangles.is_empty() {
        return Err(Error::mesh("the surface has no triangles"));
    }
    check_triangles(points.len(), triangles)?;
    let mut switches = String::from("pzQ");
    if options.radius_edge.is_some() || options.min_dihedral.is_some() {
        switches.push('q');
        switches += &number(options.radius_edge.unwrap_or(2.0));
        if let Some(d) = options.min_dihedral {
            switches.push('/');
            switches += &number(d);
        }
    }
    if let Some(v) = options.max_volume {
        if !(v > 0.0 && v.is_finite()) {
            return Err(Error::Usage(format!("maximum volume {v} must be a positive number")));
        }
        switches.push('a');
        switches += &number(v);
    }
    let mesh = run(&switches, points, &[], triangles)?;
    if mesh.tets.is_empty() {
        return Err(Error::mesh("TetGen found no enclosed volume: the surface is not closed"));
    }
    Ok(mesh)
}

/// The Delaunay tetrahedralization of scattered points; `attributes` (one Vec per value column, one
/// value per point) come back attached to the same points.
pub fn delaunay(points: &[[f64; 3]], attributes: &[Vec<f64>]) -> Result<TetgenMesh> {
    check_points(points, 4)?;
    for (k, a) in attributes.iter().enumerate() {
        if a.len() != points.len() {
            return Err(Error::mesh(format!("value column {k} has {} values for {} points", a.len(), points.len())));
        }
        if let Some(i) = a.iter().position(|v| !v.is_finite()) {
            return Err(Error::mesh(format!("value column {k} is not finite at point {i}")));
        }
    }
    let mesh = run("zQ", points, attributes, &[])?;
    if mesh.tets.is_empty() {
        return Err(Error::mesh("TetGen made no tets from the points"));
    }
    Ok(mesh)
}

/// A switch value without exponent notation (TetGen parses digits and '.').
fn number(v: f64) -> String {
    let s = format!("{v:.17}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

fn check_points(points: &[[f64; 3]], min: usize) -> Result<()> {
    if points.len() < min {
        return Err(Error::mesh(format!("{} points: TetGen needs at least {min}", points.len())));
    }
    if points.len() > i32::MAX as usize / 3 {
        return Err(Error::mesh(format!("{} points is more than TetGen can index", points.len())));
    }
    if let Some(i) = points.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        return Err(Error::mesh(format!("point {i} has a non-finite coordinate {:?}", points[i])));
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let diag = (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt();
    // TetGen aborts the process (an assert) on input with no extent along an axis.
    if let Some(axis) = (0..3).find(|&k| hi[k] - lo[k] <= 1e-12 * diag) {
        return Err(Error::mesh(format!(
            "the input is flat: no extent along {} (all points lie in a plane), so it encloses no volume",
            ["x", "y", "z"][axis]
        )));
    }
    Ok(())
}

fn check_triangles(n_points: usize, triangles: &[[u32; 3]]) -> Result<()> {
    use std::collections::HashMap;
    let mut edges: HashMap<(u32, u32), u32> = HashMap::with_capacity(triangles.len() * 3);
    for (i, t) in triangles.iter().enumerate() {
        if let Some(&v) = t.iter().find(|&&v| v as usize >= n_points) {
            return Err(Error::mesh(format!("triangle {i}: point index {v} out of range ({n_points} points)")));
        }
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            return Err(Error::mesh(format!("triangle {i} repeats a vertex: {t:?}")));
        }
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    if let Some(((a, b), n)) = edges.iter().filter(|(_, &n)| n != 2).min() {
        return Err(Error::mesh(format!(
            "the surface is not closed: edge ({a}, {b}) belongs to {n} triangle{} (a closed surface has exactly 2)",
            if *n == 1 { "" } else { "s" }
        )));
    }
    Ok(())
}

#[cfg(tetgen_linked)]
mod ffi {
    use std::os::raw::{c_char, c_double, c_int};

    #[repr(C)]
    pub struct Output {
        pub n_points: c_int,
        pub points: *mut c_double,
        pub n_point_attributes: c_int,
        pub point_attributes: *mut c_double,
        pub n_tets: c_int,
        pub tets: *mut c_int,
    }

    extern "C" {
        pub fn tetvr_tetgen_run(
            switches: *const c_char,
            points: *const c_double,
            n_points: c_int,
            point_attributes: *const c_double,
            n_point_attributes: c_int,
            triangles: *const c_int,
            n_triangles: c_int,
            out: *mut Output,
        ) -> c_int;
        pub fn tetvr_tetgen_free(out: *mut Output);
    }
}

/// TetGen is not thread-safe (global predicate state, static tables, rand()).
static TETGEN: Mutex<()> = Mutex::new(());

#[cfg(tetgen_linked)]
fn run(switches: &str, points: &[[f64; 3]], attributes: &[Vec<f64>], triangles: &[[u32; 3]]) -> Result<TetgenMesh> {
    let switches = std::ffi::CString::new(switches).expect("switches have no NUL");
    let flat: Vec<f64> = points.iter().flatten().copied().collect();
    let n_attr = attributes.len();
    // TetGen stores attributes point-major: all of point 0's, then point 1's.
    let attrs: Vec<f64> = (0..points.len()).flat_map(|i| attributes.iter().map(move |a| a[i])).collect();
    let tris: Vec<i32> = triangles.iter().flatten().map(|&v| v as i32).collect();
    let mut out = ffi::Output {
        n_points: 0,
        points: std::ptr::null_mut(),
        n_point_attributes: 0,
        point_attributes: std::ptr::null_mut(),
        n_tets: 0,
        tets: std::ptr::null_mut(),
    };
    let guard = TETGEN.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    // SAFETY: every pointer is valid for the length passed with it; the shim copies the inputs, catches
    // every C++ exception and fills `out` with arrays it owns until tetvr_tetgen_free.
    let status = unsafe {
        ffi::tetvr_tetgen_run(
            switches.as_ptr(),
            flat.as_ptr(),
            points.len() as i32,
            attrs.as_ptr(),
            n_attr as i32,
            tris.as_ptr(),
            triangles.len() as i32,
            &mut out,
        )
    };
    drop(guard);
    if status != 0 {
        return Err(Error::mesh(status_message(status)));
    }
    // SAFETY: on success the shim's arrays hold exactly the counts it reports.
    let mesh = unsafe {
        let np = out.n_points as usize;
        let pts = std::slice::from_raw_parts(out.points, 3 * np);
        let nt = out.n_tets as usize;
        let tets = if nt > 0 { std::slice::from_raw_parts(out.tets, 4 * nt) } else { &[] };
        let na = out.n_point_attributes as usize;
        let pa = if na > 0 { std::slice::from_raw_parts(out.point_attributes, na * np) } else { &[] };
        TetgenMesh {
            points: pts.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect(),
            tets: tets.chunks_exact(4).map(|t| [t[0] as u32, t[1] as u32, t[2] as u32, t[3] as u32]).collect(),
            point_attributes: (0..na).map(|k| (0..np).map(|i| pa[i * na + k]).collect()).collect(),
        }
    };
    // SAFETY: `out` was filled by the shim and is freed once.
    unsafe { ffi::tetvr_tetgen_free(&mut out) };
    Ok(mesh)
}

#[cfg(not(tetgen_linked))]
fn run(_: &str, _: &[[f64; 3]], _: &[Vec<f64>], _: &[[u32; 3]]) -> Result<TetgenMesh> {
    let _guard = TETGEN.lock();
    Err(Error::Usage(if cfg!(feature = "tetgen") {
        "this tetvr was built without TetGen (libtet1.5-dev was not installed): apt-get install libtet1.5-dev, then rebuild".into()
    } else {
        "this tetvr was built without the `tetgen` feature: rebuild with default features to mesh surfaces and points".into()
    }))
}

#[cfg(tetgen_linked)]
fn status_message(status: i32) -> String {
    match status {
        1 => "TetGen ran out of memory".into(),
        2 => "TetGen hit an internal error on this input".into(),
        3 => "the surface intersects itself: TetGen needs a surface whose triangles meet only at shared edges and vertices".into(),
        4 => "the input has a feature smaller than TetGen's tolerance (nearly coincident points or edges)".into(),
        5 => "two facets of the surface are too close to each other (nearly overlapping triangles)".into(),
        10 => "TetGen rejected the input as invalid".into(),
        other => format!("TetGen failed with status {other}"),
    }
}

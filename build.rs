//! Compiles the TetGen shim (feature `tetgen`) when Debian's libtet1.5-dev is installed.
//!
//! Without the library the crate still builds, `tetgen_linked` stays unset, and meshing commands say
//! what to install. CI sets TETVR_REQUIRE_TETGEN=1 so a missing library fails the build there instead.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(tetgen_linked)");
    println!("cargo::rustc-check-cfg=cfg(netcdf_linked)");
    println!("cargo:rerun-if-env-changed=TETVR_REQUIRE_NETCDF");
    println!("cargo::rustc-check-cfg=cfg(cgns_linked)");
    println!("cargo::rustc-check-cfg=cfg(cgns_size_64)");
    println!("cargo:rerun-if-env-changed=TETVR_REQUIRE_CGNS");
    println!("cargo:rerun-if-env-changed=TETVR_REQUIRE_TETGEN");
    println!("cargo:rerun-if-env-changed=TETGEN_INCLUDE_DIR");
    commit();
    // The browser (wasm32) has no C libraries: its formats are the pure-Rust readers'.
    if std::env::var("CARGO_CFG_TARGET_ARCH").is_ok_and(|a| a == "wasm32") {
        return;
    }
    netcdf();
    cgns();
    #[cfg(feature = "tetgen")]
    tetgen();
}

/// The commit being built, for the provenance line of measurements (`TETVR_COMMIT`; "unknown" outside
/// a git checkout).
fn commit() {
    let git = |args: &[&str]| std::process::Command::new("git").args(args).output().ok().filter(|o| o.status.success()).map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    let commit = git(&["rev-parse", "--short=7", "HEAD"]).unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=TETVR_COMMIT={commit}");
    if let Some(dir) = git(&["rev-parse", "--git-dir"]) {
        println!("cargo:rerun-if-changed={dir}/HEAD");
        if let Some(head) = git(&["symbolic-ref", "-q", "HEAD"]) {
            println!("cargo:rerun-if-changed={dir}/{head}");
        }
    }
}

/// Links Debian's libnetcdf (`libnetcdf-dev`) for netCDF-4/HDF5 Exodus files when its header is
/// there; netCDF-3 files are read in Rust either way. CI sets TETVR_REQUIRE_NETCDF=1.
fn netcdf() {
    let header = ["/usr/include/netcdf.h", "/usr/local/include/netcdf.h"].into_iter().find(|h| std::path::Path::new(h).exists());
    if header.is_none() {
        let msg = "libnetcdf not found (netcdf.h): netCDF-4/HDF5 Exodus files will be refused; install libnetcdf-dev (Debian) and rebuild to read them";
        if std::env::var_os("TETVR_REQUIRE_NETCDF").is_some() {
            panic!("{msg}");
        }
        println!("cargo:warning={msg}");
        return;
    }
    println!("cargo:rustc-cfg=netcdf_linked");
}

/// Links Debian's CGNS library (`libcgns-dev`, ADF and HDF5 files) when its header is there, noting
/// whether it was built with 64-bit sizes (`cgsize_t`). CI sets TETVR_REQUIRE_CGNS=1.
fn cgns() {
    let Some(dir) = ["/usr/include", "/usr/local/include"].into_iter().find(|d| std::path::Path::new(d).join("cgnslib.h").exists()) else {
        let msg = "the CGNS library was not found (cgnslib.h): .cgns files will be refused; install libcgns-dev (Debian) and rebuild to read them";
        if std::env::var_os("TETVR_REQUIRE_CGNS").is_some() {
            panic!("{msg}");
        }
        println!("cargo:warning={msg}");
        return;
    };
    let types = std::fs::read_to_string(std::path::Path::new(dir).join("cgnstypes.h")).unwrap_or_default();
    if types.lines().any(|l| l.split_whitespace().collect::<Vec<_>>() == ["#define", "CG_BUILD_64BIT", "1"]) {
        println!("cargo:rustc-cfg=cgns_size_64");
    }
    println!("cargo:rustc-cfg=cgns_linked");
}

#[cfg(feature = "tetgen")]
fn tetgen() {
    for f in ["ffi/tetgen_shim.cpp", "ffi/tetgen_terminate.cpp", "ffi/tetgen_shim.h"] {
        println!("cargo:rerun-if-changed={f}");
    }
    let include = std::env::var("TETGEN_INCLUDE_DIR").unwrap_or_else(|_| "/usr/include".into());
    if !std::path::Path::new(&include).join("tetgen.h").exists() {
        let msg = format!("TetGen not found ({include}/tetgen.h): install libtet1.5-dev (Debian) and rebuild to enable meshing");
        if std::env::var_os("TETVR_REQUIRE_TETGEN").is_some() {
            panic!("{msg}");
        }
        println!("cargo:warning={msg}");
        return;
    }
    cc::Build::new()
        .cpp(true)
        .include(&include)
        .include("ffi")
        .define("TETLIBRARY", None)
        .warnings(false)
        .files(["ffi/tetgen_shim.cpp", "ffi/tetgen_terminate.cpp"])
        .compile("tetvr_tetgen_shim");
    println!("cargo:rustc-link-lib=dylib=tet");
    // Export the replacement so libtet.so's PLT call binds to it (see ffi/tetgen_terminate.cpp).
    println!("cargo:rustc-link-arg=-Wl,--export-dynamic-symbol=_Z15terminatetetgenP10tetgenmeshi");
    println!("cargo:rustc-cfg=tetgen_linked");
}

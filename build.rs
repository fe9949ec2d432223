//! Builds the PCL bridge (`src/vision/pcl/bridge.cpp`) against Debian's libpcl-dev 1.13 and
//! links the PCL libraries it calls. OpenCV is linked by the `opencv` crate's own build script.

fn main() {
    println!("cargo:rerun-if-changed=src/vision/pcl/bridge.cpp");
    println!("cargo:rerun-if-changed=build.rs");
    // The bridge belongs to the `vision` feature.
    if std::env::var_os("CARGO_FEATURE_VISION").is_none() {
        return;
    }
    let mut build = cc::Build::new();
    build
        .cpp(true)
        .std("c++17")
        .opt_level(2)
        .warnings(false)
        .file("src/vision/pcl/bridge.cpp");
    let mut link_paths = Vec::new();
    // Debian ships unversioned pkg-config names (`pcl_segmentation`, not `pcl_segmentation-1.13`).
    for package in ["pcl_segmentation", "pcl_features", "eigen3"] {
        match pkg_config::Config::new()
            .cargo_metadata(false)
            .probe(package)
        {
            Ok(lib) => {
                for dir in lib.include_paths {
                    build.include(dir);
                }
                link_paths.extend(lib.link_paths);
            }
            Err(e) => panic!(
                "the PCL bridge needs `{package}` from Debian's libpcl-dev and libeigen3-dev \
                 (`make deps` installs them): {e}"
            ),
        }
    }
    build.compile("perceive_pcl_bridge");
    link_paths.sort();
    link_paths.dedup();
    for dir in link_paths {
        println!("cargo:rustc-link-search=native={}", dir.display());
    }
    for lib in [
        "pcl_segmentation",
        "pcl_features",
        "pcl_search",
        "pcl_kdtree",
        "pcl_sample_consensus",
        "pcl_common",
    ] {
        println!("cargo:rustc-link-lib=dylib={lib}");
    }
}

//! Computes the bakers' code fingerprint (see build/baker_code.rs) into `FIV_BAKER_CODE`.

#[path = "build/baker_code.rs"]
mod baker_code;

fn main() {
    let root =
        std::path::PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    for source in baker_code::BAKER_SOURCES {
        println!("cargo:rerun-if-changed={source}");
    }
    println!("cargo:rerun-if-changed=build/baker_code.rs");
    println!(
        "cargo:rustc-env=FIV_BAKER_CODE={}",
        baker_code::baker_code(&root)
    );
}

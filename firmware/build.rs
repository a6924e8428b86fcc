//! With feature `defmt`, keeps the firmware's defmt lines of level info and
//! up (defmt compiles in only errors unless `DEFMT_LOG` says otherwise); a
//! `DEFMT_LOG` in the environment still decides.

use std::env;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=DEFMT_LOG");
    if env::var_os("CARGO_FEATURE_DEFMT").is_some() && env::var_os("DEFMT_LOG").is_none() {
        println!("cargo:rustc-env=DEFMT_LOG=info");
    }
}

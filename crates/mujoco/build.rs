//! With feature `mujoco`: makes sure MuJoCo 3.17.0's C library is where mujoco-rs links it,
//! and sets this package's binaries' rpath to it.
//!
//! mujoco-rs's own build script (which runs before or beside this one) finds the library
//! through pkg-config: `.cargo/config.toml` points PKG_CONFIG_PATH at
//! `crates/mujoco/lib/pkgconfig/mujoco.pc`, which names `<repo>/target/mujoco-3.17.0/lib`
//! and needs nothing on disk. The library itself only has to exist when a binary links,
//! which is after this script: so this script fetches it (pip, PyPI's pinned wheel) when
//! it is missing. `MUJOCO_DYNAMIC_LINK_DIR`, if set, is used instead and never fetched.

use std::path::PathBuf;
use std::process::Command;

fn main() {
    println!("cargo::rerun-if-changed=build.rs");
    println!("cargo::rerun-if-changed=lib/fetch_mujoco.py");
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    if std::env::var_os("CARGO_FEATURE_MUJOCO").is_none() {
        return;
    }
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let fetch = manifest.join("lib/fetch_mujoco.py");
    let dir = match std::env::var_os("MUJOCO_DYNAMIC_LINK_DIR") {
        Some(d) => PathBuf::from(d),
        None => {
            let dir = manifest.join("../../target/mujoco-3.17.0/lib");
            if !dir.join("libmujoco.so").is_file() {
                // The project's Python (.ci/run's venv) if set, else the system's.
                let python = std::env::var("AMBIT_PYTHON").unwrap_or_else(|_| "python3".into());
                let ok = Command::new(&python)
                    .arg(&fetch)
                    .arg(&dir)
                    .status()
                    .is_ok_and(|s| s.success());
                if !ok {
                    fail(&format!(
                        "MuJoCo 3.17.0 is not in {} and `{python} {}` could not fetch it. Run \
                         `python3 crates/mujoco/lib/fetch_mujoco.py` by hand (it needs pip and \
                         PyPI), or set MUJOCO_DYNAMIC_LINK_DIR to a directory holding MuJoCo \
                         3.17.0's library as `libmujoco.so`.",
                        dir.display(),
                        fetch.display()
                    ));
                }
            }
            dir
        }
    };
    let lib = dir.join("libmujoco.so");
    if !lib.is_file() {
        fail(&format!(
            "MUJOCO_DYNAMIC_LINK_DIR={} holds no `libmujoco.so` (hint: unset it to let the build \
             fetch PyPI's mujoco==3.17.0, or run `python3 crates/mujoco/lib/fetch_mujoco.py DIR`)",
            dir.display()
        ));
    }
    let dir = dir.canonicalize().unwrap_or(dir);
    println!("cargo::rerun-if-changed={}", lib.display());
    println!("cargo::rustc-link-arg=-Wl,-rpath,{}", dir.display());
    println!("cargo::metadata=lib_dir={}", dir.display());
}

fn fail(message: &str) -> ! {
    eprintln!("error: {message}");
    std::process::exit(1);
}

//! With feature `mujoco`: this package's tests and binaries find MuJoCo's library through
//! an rpath to the directory ambit-mujoco's build script filled (DEP_AMBIT_MUJOCO_LIB_DIR).
fn main() {
    println!("cargo::rerun-if-env-changed=DEP_AMBIT_MUJOCO_LIB_DIR");
    if let Ok(dir) = std::env::var("DEP_AMBIT_MUJOCO_LIB_DIR") {
        println!("cargo::rustc-link-arg=-Wl,-rpath,{dir}");
    }
}

//! Puts MuJoCo's directory (found by tactus-sim's build script) on the rpath of this crate's
//! tests, examples and benches; link arguments do not propagate from dependencies.
fn main() {
    if let Ok(dir) = std::env::var("DEP_TACTUS_MUJOCO_LIBDIR") {
        println!("cargo::rustc-link-arg=-Wl,-rpath,{dir}");
    }
}

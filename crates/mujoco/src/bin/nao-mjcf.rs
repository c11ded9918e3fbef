//! `nao-mjcf`: writes the NAO H25 V5.0 MJCF generated from the project's URDF.
//!
//! `cargo run -p ambit-mujoco --bin nao-mjcf [OUT]` (default: robots/nao_h25_v50.mjcf.xml
//! of the repository); `--check` exits 1 if the committed file differs.

use std::path::PathBuf;

use ambit_mujoco::mjcf::{NAO_MJCF_PATH, NaoMjcf};
use anyhow::{Context, bail};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let check = args.iter().any(|a| a == "--check");
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = args
        .iter()
        .find(|a| !a.starts_with("--"))
        .map(PathBuf::from)
        .unwrap_or_else(|| repo.join(NAO_MJCF_PATH));
    let mjcf = NaoMjcf::nao_h25()?;
    if check {
        let have =
            std::fs::read_to_string(&out).with_context(|| format!("reading {}", out.display()))?;
        if have != mjcf.xml {
            bail!(
                "{} differs from the generator's output (run `cargo run -p ambit-mujoco --bin nao-mjcf`)",
                out.display()
            );
        }
        return Ok(());
    }
    std::fs::write(&out, &mjcf.xml).with_context(|| format!("writing {}", out.display()))?;
    eprintln!(
        "wrote {} ({} joints, {:.5} kg)",
        out.display(),
        mjcf.joints.len(),
        mjcf.total_mass
    );
    Ok(())
}

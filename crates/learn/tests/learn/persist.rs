//! Checkpoints: resume continues bit-for-bit where the run stopped; corrupt, truncated,
//! foreign, other-version and mismatched files are refused with a clear error.

use ambit_learn::persist::{PersistError, load_checkpoint, load_matching, save_checkpoint};
use ambit_learn::recipes::{CartPoleGrid, cartpole_config, cartpole_fql};
use ambit_learn::{CartPole, Fql, run_fql_episode};

const SEED: u64 = 5;

fn train(fql: &mut Fql, episodes: usize) -> Vec<f64> {
    let mut env = CartPole::new();
    (0..episodes)
        .map(|_| run_fql_episode(fql, &mut env, SEED).unwrap().ret)
        .collect()
}

fn reason(e: PersistError) -> String {
    e.to_string()
}

#[test]
fn resume_continues_exactly() {
    let grid = CartPoleGrid::default();
    let mut straight = cartpole_fql(&grid, cartpole_config()).unwrap();
    let all = train(&mut straight, 40);

    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cartpole.fql");
    let mut first = cartpole_fql(&grid, cartpole_config()).unwrap();
    let head = train(&mut first, 20);
    save_checkpoint(&path, &first.checkpoint("CartPole-v1", SEED)).unwrap();
    drop(first);
    // Only the target file is left: the temporary was renamed over it.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);

    let mut resumed = load_matching(&path, "CartPole-v1", &grid.partition().unwrap(), 2).unwrap();
    assert_eq!(resumed.episodes(), 20);
    let tail = train(&mut resumed, 20);
    assert_eq!([head, tail].concat(), all);
    assert_eq!(resumed.q(), straight.q());
    assert_eq!(resumed.episodes(), 40);
}

#[test]
fn bad_files_are_refused() {
    let grid = CartPoleGrid::default();
    let mut fql = cartpole_fql(&grid, cartpole_config()).unwrap();
    train(&mut fql, 3);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.fql");
    save_checkpoint(&path, &fql.checkpoint("CartPole-v1", SEED)).unwrap();
    let good = std::fs::read(&path).unwrap();
    assert_eq!(
        load_checkpoint(&path).unwrap(),
        fql.checkpoint("CartPole-v1", SEED)
    );

    let write = |bytes: &[u8]| {
        let p = dir.path().join("bad.fql");
        std::fs::write(&p, bytes).unwrap();
        p
    };
    // One flipped byte in the body.
    let mut flipped = good.clone();
    let k = flipped.len() - 10;
    flipped[k] ^= 0x01;
    assert!(reason(load_checkpoint(&write(&flipped)).unwrap_err()).contains("checksum mismatch"));
    // Truncated.
    assert!(
        reason(load_checkpoint(&write(&good[..good.len() - 7])).unwrap_err()).contains("truncated")
    );
    // Not ours.
    assert!(
        reason(load_checkpoint(&write(b"{\"q\": []}\n")).unwrap_err())
            .contains("not an Ambit FQL checkpoint")
    );
    // Another version.
    let text = String::from_utf8(good.clone())
        .unwrap()
        .replacen("AMBIT-FQL 1 ", "AMBIT-FQL 2 ", 1);
    assert!(reason(load_checkpoint(&write(text.as_bytes())).unwrap_err()).contains("version 2"));
    // Missing file.
    assert!(matches!(
        load_checkpoint(&dir.path().join("none.fql")),
        Err(PersistError::Io { .. })
    ));
    // Valid file, wrong problem.
    let other = CartPoleGrid {
        terms: [3, 3, 5, 5],
        ..grid.clone()
    };
    let e = load_matching(&path, "CartPole-v1", &other.partition().unwrap(), 2).unwrap_err();
    assert!(matches!(e, PersistError::Mismatch { .. }), "{e}");
    assert!(reason(e).contains("100 rules"));
    assert!(matches!(
        load_matching(&path, "Pendulum-v1", &grid.partition().unwrap(), 2),
        Err(PersistError::Mismatch { .. })
    ));
    assert!(matches!(
        load_matching(&path, "CartPole-v1", &grid.partition().unwrap(), 3),
        Err(PersistError::Mismatch { .. })
    ));
}

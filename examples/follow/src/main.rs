//! `follow`: the `ambit` command line with the user's `follow.follower` kind added
//! (`follow run manifests/follow.toml`, `follow check`, `follow kinds`, ...). Child
//! processes of a run are started from this binary, so they know the kind too.

use std::process::ExitCode;

use ambit_example_follow::Follower;

fn main() -> ExitCode {
    let mut r = ambit::registry();
    r.register::<Follower>();
    ambit::main_with(r)
}

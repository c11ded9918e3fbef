#!/usr/bin/env python3
"""Puts MuJoCo 3.17.0's C library where the `mujoco` feature links it.

The library is the one inside PyPI's `mujoco==3.17.0` wheel (Apache-2.0,
`mujoco/libmujoco.so.3.17.0`, glibc only). This script downloads that pinned wheel
with pip (no dependencies, the same file whatever Python runs it), checks its SHA-256,
extracts the library into DEST and adds the unversioned `libmujoco.so` symlink that
mujoco-rs links against. It is idempotent, and safe when two builds run it at once
(it extracts into a temporary directory and renames).

    python3 crates/mujoco/lib/fetch_mujoco.py [DEST]

DEST defaults to <repo>/target/mujoco-3.17.0/lib, where
crates/mujoco/lib/pkgconfig/mujoco.pc (and so the build) looks. The ambit-mujoco build
script runs it when the feature is on and the library is missing.
"""

import hashlib
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import zipfile

VERSION = "3.17.0"
WHEEL = f"mujoco-{VERSION}-cp311-cp311-manylinux_2_27_x86_64.manylinux_2_28_x86_64.whl"
WHEEL_SHA256 = "d66928d86a2d1b601bbaa4dc11db50214d17d5301bb8afd84721313b67ff0874"
LIB = f"libmujoco.so.{VERSION}"


def main() -> int:
    repo = pathlib.Path(__file__).resolve().parents[3]
    dest = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else repo / "target" / f"mujoco-{VERSION}" / "lib"
    if (dest / "libmujoco.so").is_file() and (dest / LIB).is_file():
        return 0
    dest.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=dest.parent) as tmp:
        tmp = pathlib.Path(tmp)
        cmd = [
            sys.executable, "-m", "pip", "download", "--quiet", "--no-deps",
            "--only-binary=:all:", "--python-version", "3.11", "--implementation", "cp",
            "--abi", "cp311", "--platform", "manylinux_2_28_x86_64",
            "--dest", str(tmp), f"mujoco=={VERSION}",
        ]
        done = subprocess.run(cmd)
        if done.returncode != 0:
            print(f"fetch_mujoco: `{' '.join(cmd)}` failed (exit {done.returncode}); "
                  "it needs pip and access to PyPI", file=sys.stderr)
            return 1
        wheel = tmp / WHEEL
        if not wheel.is_file():
            print(f"fetch_mujoco: pip did not download {WHEEL}; got {os.listdir(tmp)}", file=sys.stderr)
            return 1
        digest = hashlib.sha256(wheel.read_bytes()).hexdigest()
        if digest != WHEEL_SHA256:
            print(f"fetch_mujoco: {WHEEL} has SHA-256 {digest}, expected {WHEEL_SHA256}", file=sys.stderr)
            return 1
        staged = tmp / "lib"
        staged.mkdir()
        with zipfile.ZipFile(wheel) as z:
            with z.open(f"mujoco/{LIB}") as src, open(staged / LIB, "wb") as out:
                shutil.copyfileobj(src, out)
            with z.open(f"mujoco-{VERSION}.dist-info/licenses/LICENSE") as src, \
                    open(staged / "LICENSE", "wb") as out:
                shutil.copyfileobj(src, out)
        (staged / LIB).chmod(0o755)
        (staged / "libmujoco.so").symlink_to(LIB)
        try:
            staged.rename(dest)
        except OSError:
            # Another build got there first; theirs is the same file.
            if not (dest / "libmujoco.so").is_file():
                raise
    return 0


if __name__ == "__main__":
    sys.exit(main())

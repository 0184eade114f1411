"""Checks of what would be published (``make package-check``).

Builds the wheel and the sdist with maturin and lists the crate package with cargo, then
checks that

* the wheel is under ``MAX_WHEEL_BYTES`` (the release profile strips the extension),
* both licence files are in the wheel (``.dist-info/licenses/``), the sdist and the crate,
* the wheel's version is the crate's (one version number, in Cargo.toml),
* ``cargo publish --dry-run --no-verify`` accepts the crate (it needs the registry index:
  reported as skipped when that cannot be reached).

Usage: ``python .ci/package_check.py`` from the repository root, in the venv that has
maturin. Prints one line per check; exits 1 on the first failure.
"""

from __future__ import annotations

import os
import pathlib
import re
import subprocess
import sys
import tarfile
import tempfile
import tomllib
import zipfile

MAX_WHEEL_BYTES = 2_000_000
LICENCES = ("LICENSE-MIT", "LICENSE-APACHE")
ROOT = pathlib.Path(__file__).resolve().parents[1]


def run(*args: str) -> str:
    proc = subprocess.run(args, cwd=ROOT, capture_output=True, text=True)
    if proc.returncode != 0:
        fail(f"{' '.join(args)} exited with {proc.returncode}:\n{proc.stderr[-3000:]}")
    return proc.stdout


def fail(message: str) -> None:
    print(f"package-check: FAIL: {message}", file=sys.stderr, flush=True)
    sys.exit(1)


def ok(message: str) -> None:
    print(f"package-check: ok: {message}", flush=True)


def missing_licences(names: list[str], where: str) -> None:
    for licence in LICENCES:
        if not any(name.endswith("/" + licence) or name == licence for name in names):
            fail(f"{licence} is not in the {where}")


def main() -> None:
    version = tomllib.loads((ROOT / "Cargo.toml").read_text())["package"]["version"]
    maturin = pathlib.Path(sys.executable).with_name("maturin")
    with tempfile.TemporaryDirectory() as out:
        run(str(maturin), "build", "--release", "--quiet", "--out", out)
        run(str(maturin), "sdist", "--out", out)
        wheels = sorted(pathlib.Path(out).glob("*.whl"))
        sdists = sorted(pathlib.Path(out).glob("*.tar.gz"))
        if len(wheels) != 1 or len(sdists) != 1:
            fail(f"expected one wheel and one sdist, got {[p.name for p in wheels + sdists]}")
        wheel, sdist = wheels[0], sdists[0]

        size = wheel.stat().st_size
        if size >= MAX_WHEEL_BYTES:
            fail(f"wheel {wheel.name} is {size / 1e6:.2f} MB, limit {MAX_WHEEL_BYTES / 1e6:.2f} MB")
        ok(f"wheel {wheel.name}: {size / 1e6:.2f} MB (< {MAX_WHEEL_BYTES / 1e6:.2f} MB)")

        with zipfile.ZipFile(wheel) as zf:
            names = zf.namelist()
            licences = [n for n in names if re.fullmatch(r"[^/]+\.dist-info/licenses/.+", n)]
            missing_licences(licences, "wheel's .dist-info/licenses/")
            metadata = next(n for n in names if n.endswith(".dist-info/METADATA"))
            text = zf.read(metadata).decode()
        wheel_version = re.search(r"^Version: (.+)$", text, re.M)
        if wheel_version is None or wheel_version.group(1).strip() != version:
            fail(f"wheel version {wheel_version and wheel_version.group(1)!r} is not Cargo.toml's {version!r}")
        ok(f"wheel holds both licence files and version {version} (Cargo.toml's)")

        with tarfile.open(sdist) as tf:
            missing_licences(tf.getnames(), "sdist")
        ok(f"sdist {sdist.name} holds both licence files")

    # --allow-dirty: the check runs on work in progress too; CI runs it on a clean clone.
    listed = run(os.environ.get("CARGO", "cargo"), "package", "--list", "--allow-dirty", "--offline").split()
    missing_licences(listed, "crate package (cargo package --list)")
    ok(f"crate package lists both licence files ({len(listed)} files)")

    # cargo publish reads the registry index even in a dry run: without a network the check
    # is reported as skipped (the package itself was checked above), never as passed.
    proc = subprocess.run([os.environ.get("CARGO", "cargo"), "publish", "--dry-run", "--no-verify", "--allow-dirty"],
                          cwd=ROOT, capture_output=True, text=True)
    if proc.returncode == 0:
        ok("cargo publish --dry-run --no-verify accepts the crate")
    elif re.search(r"(?i)failed to (download|query|fetch)|unable to update registry|could not resolve|network|http|timed out",
                   proc.stderr):
        print("package-check: skipped: cargo publish --dry-run (registry unreachable): "
              + proc.stderr.strip().splitlines()[-1], flush=True)
    else:
        fail(f"cargo publish --dry-run --no-verify exited with {proc.returncode}:\n{proc.stderr[-3000:]}")


if __name__ == "__main__":
    main()

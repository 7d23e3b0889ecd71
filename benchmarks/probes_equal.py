"""Whether this tree's runs give the probes of a git revision's, to the last bit.

    python benchmarks/probes_equal.py REV [--t-end 1] [--dp M] [--scenes scenes/a.toml ...]

Runs every shipped scene (or the ones given) for `--t-end` simulated seconds with this tree
and with `git archive REV` (unpacked to a temporary directory and put first on PYTHONPATH),
each in its own `tisph run` process, and compares the two probes.csv files byte by byte.
A refactoring that claims "behaviour unchanged" must pass this.  Prints one line a scene and
exits 1 if any differs.
"""
import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def run(scene: Path, out: Path, args, pythonpath: str | None) -> Path:
    env = dict(__import__("os").environ)
    if pythonpath:
        env["PYTHONPATH"] = pythonpath
    cmd = [sys.executable, "-m", "tisph", "run", str(scene), "--out", str(out), "--force", "--t-end", str(args.t_end),
           "--set", "output.snapshot_interval=0", "--set", "output.checkpoint_interval=0"]
    if args.dp:
        cmd += ["--dp", str(args.dp)]
    subprocess.run(cmd, check=True, env=env, cwd=pythonpath or ROOT, stdout=subprocess.DEVNULL)
    return out / "probes.csv"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rev")
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--dp", type=float)
    ap.add_argument("--scenes", nargs="*", type=Path, default=sorted((ROOT / "scenes").glob("*.toml")))
    args = ap.parse_args()
    differ = 0
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        old = tmp / "old"
        old.mkdir()
        archive = subprocess.run(["git", "archive", args.rev, "tisph"], cwd=ROOT, check=True,
                                 capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(old)], input=archive, check=True)
        for scene in args.scenes:
            scene = scene.resolve()
            new_csv = run(scene, tmp / "new" / scene.stem, args, None)
            old_csv = run(scene, tmp / "rev" / scene.stem, args, str(old))
            same = new_csv.read_bytes() == old_csv.read_bytes()
            rows = len(new_csv.read_text().splitlines()) - 1
            print(f"{scene.name:28s} {rows:4d} rows  {'equal to the bit' if same else 'DIFFERENT'}", flush=True)
            differ += not same
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())

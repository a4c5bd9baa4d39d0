"""What the study scripts (reseat-pair.py, smooth-heap.py) share: the binary they call and one
logged call of it, one thread each."""
import os
import pathlib
import subprocess
import sys

REPO = pathlib.Path(__file__).resolve().parent.parent.parent


def binary():
    """$GS, default target/release/grainspread of this checkout; exits naming it when absent."""
    gs = os.environ.get("GS", str(REPO / "target/release/grainspread"))
    if not os.access(gs, os.X_OK):
        sys.exit(f"error: no grainspread binary at {gs} (cargo build --release, or set GS)")
    return gs


def call(gs, args, log):
    """Runs `gs --quiet ARGS` on one thread, its output into the file `log`; returns its exit code."""
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    with open(log, "w") as f:
        return subprocess.run([gs, "--quiet", *args], stdout=f, stderr=subprocess.STDOUT, env=env).returncode


def call_or_exit(gs, args, log):
    """`call`, exiting with the command and its log when it fails."""
    rc = call(gs, args, log)
    if rc != 0:
        sys.exit(f"error: grainspread {' '.join(args)} exited {rc}; see {log}")

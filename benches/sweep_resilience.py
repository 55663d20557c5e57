"""What an interrupted, resumed or worker-killed ``tactical`` sweep keeps (issue 16).

    .venv/bin/python benches/sweep_resilience.py [--seeds 3] [--dir DIR]

1. ``swarmsmc sweep tactical --seeds N --set controller.boundary_layer=2,5 --out full.csv``
   uninterrupted;
2. the same into ``part.csv``, SIGINT once 2 rows are in the file: the rows kept, the
   message, the exit status; then ``--resume``; then ``part.csv`` against ``full.csv``,
   byte for byte and row by row;
3. the same sweep through the API on the local pool (``executor="process"``), with one
   worker SIGKILLed once the first row is in: the rows that come back, and the error row.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ARGS = ["--set", "controller.boundary_layer=2,5", "--no-progress"]
KILL_SCRIPT = """
import json, sys
import swarmsmc as sw
t = sw.sweep("tactical", seeds=int(sys.argv[2]), grid={"controller.boundary_layer": [2, 5]},
             executor="process", workers=2, out=sys.argv[1])
print(json.dumps({"rows": len(t), "errors": [r["error"] for r in t.failed]}))
"""


def rows(p: Path) -> int:
    return max(0, p.read_bytes().count(b"\n") - 1) if p.exists() else 0


def cli(out: Path, seeds: int, *extra: str) -> list[str]:
    return [sys.executable, "-m", "swarmsmc", "sweep", "tactical", "--seeds", str(seeds),
            *ARGS, "--out", str(out), *extra]  # fmt: skip


def workers_of(pid: int) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
                cmd = (d / "cmdline").read_bytes()
            except OSError:
                continue
            if ppid == pid and b"swarmsmc.sweep._worker" in cmd:
                out.append(int(d.name))
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--dir")
    a = ap.parse_args()
    d = Path(a.dir or tempfile.mkdtemp(prefix="sweep_resilience_"))
    d.mkdir(parents=True, exist_ok=True)
    n = 2 * a.seeds
    full, part = d / "full.csv", d / "part.csv"
    for f in (full, part, d / "killed.csv"):
        f.unlink(missing_ok=True)

    t0 = time.perf_counter()
    r = subprocess.run(cli(full, a.seeds), capture_output=True, text=True)
    print(f"uninterrupted: exit {r.returncode}, {rows(full)} rows, "
          f"{time.perf_counter() - t0:.1f} s")  # fmt: skip

    p = subprocess.Popen(cli(part, a.seeds), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)  # fmt: skip
    while rows(part) < 2 and p.poll() is None:
        time.sleep(0.01)
    t_sig = time.perf_counter()
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    print(f"\ninterrupted (SIGINT with 2 rows in the file): exit {p.returncode} after "
          f"{time.perf_counter() - t_sig:.2f} s, {rows(part)} of {n} rows kept")  # fmt: skip
    print("  " + "\n  ".join(line for line in err.splitlines() if "interrupted" in line
                             or "resume" in line))  # fmt: skip
    r = subprocess.run(cli(part, a.seeds, "--resume"), capture_output=True, text=True)
    print(f"resumed: exit {r.returncode}, {rows(part)} rows")
    same = part.read_bytes() == full.read_bytes()
    lf, lp = full.read_text().splitlines(), part.read_text().splitlines()
    diff = sum(x != y for x, y in zip(lf, lp, strict=False)) + abs(len(lf) - len(lp))
    print(f"resumed file vs uninterrupted file: identical bytes: {same}; "
          f"{len(lp) - 1} vs {len(lf) - 1} rows; {diff} lines differ")  # fmt: skip

    killed = d / "killed.csv"
    script = d / "kill_script.py"
    script.write_text(KILL_SCRIPT, encoding="utf-8")
    p = subprocess.Popen([sys.executable, str(script), str(killed), str(a.seeds)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    while (rows(killed) < 1 or not workers_of(p.pid)) and p.poll() is None:
        time.sleep(0.01)
    victim = workers_of(p.pid)[0]
    os.kill(victim, signal.SIGKILL)
    out, err = p.communicate(timeout=300)
    info = json.loads(out.splitlines()[-1])
    lk = killed.read_text().splitlines()
    same_rows = sum(x == y for x, y in zip(lf[1:], lk[1:], strict=False))
    print(f"\nworker {victim} SIGKILLed with 1 row in: exit {p.returncode}, "
          f"{info['rows']} of {n} rows back, {len(info['errors'])} error row(s); "
          f"{same_rows} rows identical to the uninterrupted file's")  # fmt: skip
    for e in info["errors"]:
        print(f"  {e}")


if __name__ == "__main__":
    main()

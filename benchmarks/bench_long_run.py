"""Long runs: peak memory against run length, and a long run killed and resumed (issue 15;
not a test).

``rss``: ``planetflex run INPUT --model rm --revolutions N --no-plots --json`` for each N
(interleaved, ``--repeat`` times) on the committed input: peak resident memory of the
process (``os.wait4``), wall time, results size, restart files written. The samples stream
to ``results.partial/`` and are joined chunk by chunk; the summary reads the results file
lazily (dask), so the peak should not grow with N.

``kill``: a run of ``--revolutions N`` is killed with SIGKILL once its restart file is past
``--kill-at`` of the run, then ``planetflex resume`` finishes it: wall time and peak memory
of both parts, the restart file's size and the revolutions redone (the work since the last
restart file).

Usage: ``python benchmarks/bench_long_run.py rss --revolutions 1 20 [--repeat 2]``,
``python benchmarks/bench_long_run.py kill --revolutions 125 --kill-at 0.5``; ``--save NAME``
writes benchmarks/results/NAME.json.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from common import INPUT, emit, load, machine

EXE = str(Path(sys.executable).with_name("planetflex"))


def _wait(proc: subprocess.Popen[str]) -> tuple[int, float]:
    """Exit code and peak RSS [MB] of ``proc``."""
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    return proc.returncode, usage.ru_maxrss / 1024.0


def _size(folder: Path) -> float:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file()) / 1e6


def run(revs: float, out: Path) -> dict[str, Any]:
    """One RM run of ``revs`` revolutions; its figures."""
    args = [EXE, "run", str(INPUT), "--model", "rm", "--revolutions", str(revs), "--no-plots",
            "--out", str(out), "--json"]
    load0 = load()
    t = time.perf_counter()
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    code, rss = _wait(proc)
    wall = time.perf_counter() - t
    stdout = proc.stdout.read() if proc.stdout else ""
    if code != 0:
        raise RuntimeError(f"{' '.join(args)}: exit {code}: {proc.stderr.read()[-2000:]}")
    data = json.loads(stdout)
    ck = out / "checkpoint.npz"
    return {"revolutions": revs, "wall_s": wall, "peak_rss_mb": rss,
            "results_mb": (out / "results.nc").stat().st_size / 1e6,
            "restart_file_mb": ck.stat().st_size / 1e6 if ck.exists() else 0.0,
            "samples": data["samples"], "steps": data.get("steps"),
            "timings": data.get("timings"), "load_start": load0, "load_end": load()}


def bench_rss(revolutions: list[float], repeat: int, base: Path) -> dict[str, Any]:
    rows: dict[str, list[dict[str, Any]]] = {str(r): [] for r in revolutions}
    for i in range(repeat):                     # interleaved
        for r in revolutions:
            out = base / f"rss_{r}_{i}"
            rows[str(r)].append(run(r, out))
            print(json.dumps({k: v for k, v in rows[str(r)][-1].items() if k != "timings"}),
                  file=sys.stderr)
    summary = {r: {"peak_rss_mb_median": statistics.median(x["peak_rss_mb"] for x in v),
                   "peak_rss_mb_min": min(x["peak_rss_mb"] for x in v),
                   "wall_s_median": statistics.median(x["wall_s"] for x in v),
                   "results_mb": v[0]["results_mb"]} for r, v in rows.items()}
    first, last = str(revolutions[0]), str(revolutions[-1])
    ratio = summary[last]["peak_rss_mb_median"] / summary[first]["peak_rss_mb_median"]
    return {"runs": rows, "summary": summary, "rss_ratio_last_to_first": ratio}


def _restart_time(folder: Path) -> float:
    from planetflex.runs.restart import CHECKPOINT, read_checkpoint

    try:
        return float(read_checkpoint(folder / CHECKPOINT, state=False).meta["time"])
    except Exception:                           # not there yet, or being replaced
        return -1.0


def bench_kill(revs: float, kill_at: float, base: Path) -> dict[str, Any]:
    out = base / "killed"
    args = [EXE, "run", str(INPUT), "--model", "rm", "--revolutions", str(revs), "--no-plots",
            "--out", str(out), "--json"]
    from planetflex.config import load_config

    cfg = load_config(INPUT)
    expected = 2 * math.pi * revs / cfg.loads.rated_carrier_speed
    load0 = load()
    t = time.perf_counter()
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    while proc.poll() is None and _restart_time(out) < kill_at * expected:
        time.sleep(1.0)
    at = _restart_time(out)
    proc.send_signal(signal.SIGKILL)
    code, rss1 = _wait(proc)
    wall1 = time.perf_counter() - t
    ck_mb = (out / "checkpoint.npz").stat().st_size / 1e6
    t = time.perf_counter()
    res = subprocess.Popen([EXE, "resume", str(out), "--no-plots", "--json"],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    code2, rss2 = _wait(res)
    wall2 = time.perf_counter() - t
    if code2 != 0:
        raise RuntimeError(f"resume failed: {res.stderr.read()[-2000:] if res.stderr else ''}")
    data = json.loads(res.stdout.read() if res.stdout else "{}")
    return {"revolutions": revs, "killed_exit": code, "restart_time_s": at,
            "expected_time_s": expected, "first_part_wall_s": wall1, "first_part_rss_mb": rss1,
            "resume_wall_s": wall2, "resume_rss_mb": rss2, "restart_file_mb": ck_mb,
            "status": data.get("status"), "final_theta_c_rev": data["final_theta_c"] /
            (2 * math.pi), "samples": data["samples"], "results_mb":
            (out / "results.nc").stat().st_size / 1e6, "load_start": load0,
            "load_end": load()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("mode", choices=("rss", "kill"))
    ap.add_argument("--revolutions", type=float, nargs="+", default=[1.0, 20.0])
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--kill-at", type=float, default=0.5)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--save", default=None)
    ap.add_argument("--keep", default=None, help="folder for the runs (default: temporary)")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(a.keep) if a.keep else Path(tmp)
        base.mkdir(parents=True, exist_ok=True)
        if a.mode == "rss":
            res = bench_rss(a.revolutions, a.repeat, base)
        else:
            res = bench_kill(a.revolutions[-1], a.kill_at, base)
        res["disk_mb"] = _size(base)
    emit({"benchmark": f"long_run_{a.mode}", "machine": machine(), "input": INPUT.name,
          **res}, a.json, a.save)


if __name__ == "__main__":
    main()

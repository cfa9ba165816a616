#!/usr/bin/env python3
"""Soak test: many trials in one `doorsim run` process, recording every 100th, while
resident memory and open file descriptors are sampled from /proc once a second.

    python3 tests/soak.py [--doorsim target/release/doorsim] [--trials 10000]

Writes soak.csv (elapsed s, trials done, RSS MiB, open fds) into the run folder and exits
1 when memory grows over the run (last-quarter median above 1.05 × the second-quarter
median plus 4 MiB), file descriptors or threads leak (more at the end than ever in the
first quarter, plus 2), the run fails, or a recording is missing.
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SCENARIO = os.path.join(HERE, "..", "scenarios", "suites", "smoke", "wide_door_open.toml")


def sample(pid):
    with open(f"/proc/{pid}/status") as f:
        rss_kib = next(int(line.split()[1]) for line in f if line.startswith("VmRSS:"))
    fds = len(os.listdir(f"/proc/{pid}/fd"))
    threads = len(os.listdir(f"/proc/{pid}/task"))
    return rss_kib / 1024.0, fds, threads


def lines_in(path):
    try:
        with open(path, "rb") as f:
            return sum(1 for _ in f)
    except FileNotFoundError:
        return 0


def quarter(rows, q):
    n = len(rows)
    return rows[n * q // 4 : max(n * (q + 1) // 4, n * q // 4 + 1)]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--doorsim", default=os.path.join(HERE, "..", "target", "release", "doorsim"))
    p.add_argument("--trials", type=int, default=10000)
    p.add_argument("--every", type=int, default=100)
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--out", default=None)
    a = p.parse_args()
    out = a.out or tempfile.mkdtemp(prefix="doorsim-soak-")
    run_dir = os.path.join(out, "run")
    cmd = [a.doorsim, "run", SCENARIO, "--pipeline", "laser", "--trials", str(a.trials),
           "--record-every", str(a.every), "--jobs", str(a.jobs), "--out", run_dir]
    print(" ".join(cmd), flush=True)
    start = time.monotonic()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    rows = []
    results = os.path.join(run_dir, "results.jsonl")
    while proc.poll() is None:
        try:
            rss, fds, threads = sample(proc.pid)
        except (FileNotFoundError, ProcessLookupError, StopIteration):
            break
        rows.append((time.monotonic() - start, lines_in(results), rss, fds, threads))
        time.sleep(1.0)
    _, err = proc.communicate()
    elapsed = time.monotonic() - start
    with open(os.path.join(out, "soak.csv"), "w") as f:
        f.write("elapsed_s,trials_done,rss_mib,open_fds,threads\n")
        for r in rows:
            f.write(f"{r[0]:.1f},{r[1]},{r[2]:.1f},{r[3]},{r[4]}\n")
    problems = []
    if proc.returncode != 0:
        problems.append(f"doorsim exited {proc.returncode}: {err.strip()[-2000:]}")
    done = lines_in(results)
    if done != a.trials:
        problems.append(f"{done} of {a.trials} trials in results.jsonl")
    recordings = os.path.join(run_dir, "recordings")
    rrds = [n for n in os.listdir(recordings) if n.endswith(".rrd")] if os.path.isdir(recordings) else []
    expected = (a.trials + a.every - 1) // a.every
    if len(rrds) != expected:
        problems.append(f"{len(rrds)} recordings, expected {expected}")
    if len(rows) >= 8:
        rss_q2 = statistics.median(r[2] for r in quarter(rows, 1))
        rss_q4 = statistics.median(r[2] for r in quarter(rows, 3))
        fds_early = max(r[3] for r in quarter(rows, 0))
        fds_end = rows[-1][3]
        threads_early = max(r[4] for r in quarter(rows, 0))
        threads_end = rows[-1][4]
        print(f"{done} trials in {elapsed:.0f} s; {len(rrds)} recordings; "
              f"RSS median {rss_q2:.1f} MiB (2nd quarter) → {rss_q4:.1f} MiB (last quarter), "
              f"max {max(r[2] for r in rows):.1f} MiB; open fds {fds_early} (first quarter, max) → {fds_end} (end); "
              f"threads {threads_early} → {threads_end}")
        if rss_q4 > 1.05 * rss_q2 + 4.0:
            problems.append(f"resident memory grew: {rss_q2:.1f} → {rss_q4:.1f} MiB")
        if fds_end > fds_early + 2:
            problems.append(f"file descriptors leak: {fds_early} → {fds_end}")
        if threads_end > threads_early + 2:
            problems.append(f"threads leak: {threads_early} → {threads_end}")
    else:
        problems.append(f"only {len(rows)} samples: run more trials to judge memory")
    print(f"samples in {os.path.join(out, 'soak.csv')}")
    for m in problems:
        print("FAIL:", m, file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())

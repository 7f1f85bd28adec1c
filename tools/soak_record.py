"""Soak: a real-time recording run for an hour, its resident memory sampled from outside.

Runs `mcaframe run TARGET --rate HZ --duration S --record FILE` (real-time clock, the same
command a user runs) as a child process and reads its VmRSS from /proc/<pid>/status every
`--every` seconds. The check: RSS at the end within `--tolerance` percent (default 5) of RSS
after the warm-up (default the first minute of the loop: the recorder's staging rings hold one
Python float and int per cycle until they wrap, which takes capacity/rate seconds, 17 s for the
example). Time counts from the start of the loop (the executor's "real clock" line), so
imports, plan compile and mlockall come before it. The table shows every sample; the summary
gives start, warm-up, middle and end, the drift in percent and the least-squares slope in KB/s
after the warm-up.

    python tools/soak_record.py                          # example at 1 kHz for one hour
    python tools/soak_record.py --duration 300 --every 10
    python tools/soak_record.py --no-record              # the same run without recording

A benchmark-style check, run by hand and reported: it takes an hour, not a unit test. Exit
status 0 when RSS stayed within the tolerance and the run itself exited 0, 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

LOOP_LINE = "real clock ("
END_MARGIN_S = 1.0


def rss_kb(pid: int) -> int | None:
    """Resident set size of a live process in KB; None once it has gone."""
    try:
        with open(f"/proc/{pid}/status") as status:
            for line in status:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except (FileNotFoundError, ProcessLookupError):
        return None
    return None  # a zombie has no VmRSS line


def slope_kb_per_s(samples: list[tuple[float, int, int]]) -> float:
    """Least-squares slope of RSS over time (KB/s); 0 for fewer than two samples."""
    if len(samples) < 2:
        return 0.0
    ts = [s[0] for s in samples]
    rs = [s[1] for s in samples]
    mt, mr = sum(ts) / len(ts), sum(rs) / len(rs)
    var = sum((t - mt) ** 2 for t in ts)
    return sum((t - mt) * (r - mr) for t, r in zip(ts, rs, strict=True)) / var if var else 0.0


def loop_started(log_path: Path) -> bool:
    """The executor prints its clock line just before the first cycle."""
    with open(log_path, errors="replace") as log:
        return any(LOOP_LINE in line for line in log)


def schedule(duration: float, every: float) -> list[float]:
    """Sample times from the loop's start: every `every` s, the last one a second before the
    loop ends (shutdown, munlockall and the summary change RSS; that is not what is measured)."""
    last = duration - END_MARGIN_S
    times = [k * every for k in range(int(last // every) + 1)]
    return times if times[-1] >= last - 1e-9 else times + [last]


def nearest(samples: list[tuple[float, int, int]], t: float) -> tuple[float, int, int]:
    return min(samples, key=lambda s: abs(s[0] - t))


def run(args) -> int:
    workdir = Path(tempfile.mkdtemp(prefix="mcaframe-soak-", dir=args.dir))
    record = None if args.no_record else workdir / "soak.mcap"
    command = [sys.executable, "-m", "mcaframe", "run", args.target, "--rate", args.rate,
               "--duration", str(args.duration)]
    if record is not None:
        command += ["--record", str(record)]
    log_path = workdir / "run.log"
    print(f"soak: {' '.join(command[2:])}")
    print(f"soak: sampling VmRSS every {args.every:g} s, warm-up {args.warmup:g} s, "
          f"tolerance {args.tolerance:g} %; run output in {log_path}", flush=True)
    samples: list[tuple[float, int, int]] = []  # (elapsed s, RSS KB, recorded bytes)
    with open(log_path, "w") as log:
        child = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT)
        while child.poll() is None and not loop_started(log_path):
            time.sleep(0.1)
        started = time.monotonic()
        print(f"{'elapsed s':>10}{'RSS MB':>10}{'vs warm-up KB':>15}{'recorded MB':>13}",
              flush=True)
        reference = None
        for at in schedule(args.duration, args.every):
            time.sleep(max(0.0, started + at - time.monotonic()))
            value = rss_kb(child.pid)
            if value is None or child.poll() is not None:
                break
            elapsed = time.monotonic() - started
            size = record.stat().st_size if record is not None and record.exists() else 0
            samples.append((elapsed, value, size))
            if reference is None and elapsed >= args.warmup:
                reference = value
            delta = f"{value - reference:+d}" if reference is not None else "(warm-up)"
            print(f"{elapsed:>10.0f}{value / 1024:>10.1f}{delta:>15}{size / 1e6:>13.1f}",
                  flush=True)
        code = child.wait()
    return report(args, samples, code, record, log_path, workdir)


def report(args, samples, code: int, record, log_path: Path, workdir: Path) -> int:
    after = [s for s in samples if s[0] >= args.warmup]
    problems = []
    if code != 0:
        problems.append(f"the run exited {code} (see {log_path})")
    if not after:
        problems.append(f"no sample after the {args.warmup:g} s warm-up")
        result = {"samples": len(samples)}
    else:
        first, last = after[0], after[-1]
        middle = nearest(after, (first[0] + last[0]) / 2)
        drift = 100.0 * (last[1] - first[1]) / first[1]
        result = {
            "target": args.target, "rate": args.rate, "duration_s": args.duration,
            "recording": record is not None, "exit_code": code,
            "rss_kb": {"start": samples[0][1], "warm_up": first[1], "middle": middle[1],
                       "end": last[1], "peak": max(s[1] for s in samples)},
            "at_s": {"start": round(samples[0][0], 1), "warm_up": round(first[0], 1),
                     "middle": round(middle[0], 1), "end": round(last[0], 1)},
            "drift_percent": drift,
            "slope_kb_per_s": slope_kb_per_s(after),
            "recorded_bytes": last[2],
            "tolerance_percent": args.tolerance,
        }
        if abs(drift) > args.tolerance:
            problems.append(f"RSS drifted {drift:+.2f} % (tolerance {args.tolerance:g} %)")
        for name in ("start", "warm_up", "middle", "end"):
            print(f"soak: RSS {name:<8} {result['rss_kb'][name] / 1024:8.1f} MB "
                  f"at {result['at_s'][name]:7.0f} s")
        print(f"soak: drift {drift:+.2f} % between {first[0]:.0f} s and {last[0]:.0f} s, "
              f"slope {result['slope_kb_per_s']:+.2f} KB/s "
              f"({result['slope_kb_per_s'] * 3600 / 1024:+.1f} MB per hour), "
              f"recorded {last[2] / 1e6:.0f} MB")
    result["problems"] = problems
    if args.json:
        print(json.dumps(result, indent=2))
    print(f"soak: {'FAIL: ' + '; '.join(problems) if problems else 'PASS'}")
    if not args.keep:
        if record is not None and record.exists():
            record.unlink()
        if not problems:
            log_path.unlink(missing_ok=True)
            os.rmdir(workdir)
    return 1 if problems else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--target", default="example", help="what `mcaframe run` runs")
    parser.add_argument("--rate", default="1000", help="--rate of `mcaframe run` (Hz)")
    parser.add_argument("--duration", type=float, default=3600.0, help="seconds of real time")
    parser.add_argument("--every", type=float, default=60.0, help="seconds between samples")
    parser.add_argument("--warmup", type=float, default=60.0,
                        help="seconds before the reference sample")
    parser.add_argument("--tolerance", type=float, default=5.0, help="allowed drift, percent")
    parser.add_argument("--no-record", action="store_true", help="the same run, not recorded")
    parser.add_argument("--dir", default=None, help="where the recording goes (default: tmp)")
    parser.add_argument("--keep", action="store_true", help="keep the recording and run log")
    parser.add_argument("--json", action="store_true", help="also print the result as JSON")
    args = parser.parse_args(argv)
    for name in ("duration", "every", "warmup"):
        value = getattr(args, name)
        if not 0 < value < float("inf"):
            parser.error(f"--{name} must be a positive number of seconds (got {value:g})")
    if args.warmup >= args.duration - END_MARGIN_S:
        parser.error(f"--warmup {args.warmup:g} s leaves nothing of --duration "
                     f"{args.duration:g} s to measure")
    return run(args)


if __name__ == "__main__":
    sys.exit(main())

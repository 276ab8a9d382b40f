#!/usr/bin/env python3
"""Side by side: stock pyrender against the fast renderer on the same 81,920-triangle scene.

    scripts/side_by_side.py [--fast BINARY] [--rounds N] [--modes phong,gouraud,flat]
                            [--image f64|f32|u8] [--json]

Each round runs `scripts/bench_pyrender.py --runs 10 --stock` (in the project's venv; its median
frame) and then, for each mode, `examples/fast_frame -- 20 MODE reused peer IMAGE` (its median
frame), and takes the ratio pyrender / fast of that round. IMAGE is the image the fast frames
render into: `f64` (the default, 32 bytes a pixel, what `render --renderer fast` renders an sRGB
PNG from), `f32` (16 bytes a pixel, like the patched peer's RGBA32F read-back) or `u8` (the linear
PNG codes, 4 bytes a pixel, like stock pyrender's RGBA8 colour read-back; it also reads back a
float depth, 8 bytes a pixel in all). The machine is shared and its speed drifts from second to
second, so only measurements taken seconds apart are set against each other, and the summary is the
median over rounds of those per-round ratios (with their range), not a ratio of separately taken
medians. Both sides are medians of their frames: a descheduled frame moves a mean, not a median.
The first line gives the UTC start and the host's CPU (`started` and `host` in the JSON): the
sessions do not all run on the same machine, and both renderers' speed differs between CPUs
(pyrender 112-123 ms on a quiet Zen 5, 198-206 ms on a Zen 3, 2026-12-24; up to 202 ms on the
Zen 5 when its host was busy).

Build the binary first: `cargo build --release --example fast_frame` (the default path).
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def pyrender_ms(python):
    out = subprocess.run(
        [python, os.path.join(ROOT, "scripts", "bench_pyrender.py"), "--runs", "10", "--stock"],
        cwd=ROOT, check=True, capture_output=True, text=True,
    ).stdout
    line = [l for l in out.splitlines() if l.startswith("{")][-1]
    return json.loads(line)["median_ms"]


def fast_ms(binary, mode, image):
    out = subprocess.run([binary, "20", mode, "reused", "peer", image], check=True,
                         capture_output=True, text=True).stdout
    # "<mean> ms per frame (mean; median <median> ms, fastest <fastest> ms; ..."
    words = out.split()
    return float(words[words.index("median") + 1])


def host():
    """The CPU this run measured, from /proc/cpuinfo: the sessions do not all run on the same
    machine, and figures from different CPUs are not comparable (both renderers' speed moves,
    not only ours)."""
    info = {}
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if not line.strip():
                    break  # the first CPU's block is enough
                key, _, value = line.partition(":")
                info[key.strip()] = value.strip()
    except OSError:
        return {"cpu": "unknown", "cpus": os.cpu_count()}
    flags = info.get("flags", "").split()
    return {
        "cpu": info.get("model name", "unknown"),
        "family": info.get("cpu family"),
        "model": info.get("model"),
        "cpus": os.cpu_count(),
        "avx512": "avx512f" in flags,
    }


def describe(h):
    if "family" not in h:
        return f"{h['cpu']}, {h['cpus']} CPUs"
    return (f"{h['cpu']} (CPU family {h['family']}, model {h['model']}), {h['cpus']} CPUs, "
            f"AVX-512 {'yes' if h['avx512'] else 'no'}")


def fail(msg):
    print(f"side_by_side.py: {msg}", file=sys.stderr)
    sys.exit(2)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fast", default=os.path.join(ROOT, "target", "release", "examples", "fast_frame"))
    ap.add_argument("--rounds", type=int, default=12)
    ap.add_argument("--modes", default="phong,gouraud,flat")
    ap.add_argument("--image", default="f64", choices=["f64", "f32", "u8"],
                    help="the fast frames' image (default f64)")
    ap.add_argument("--json", action="store_true", help="one JSON object instead of the table")
    a = ap.parse_args()
    python = os.path.join(ROOT, ".venv", "bin", "python")
    if not os.path.exists(python):
        fail("no .venv: run `bash scripts/setup_python.sh` first")
    if not os.path.exists(a.fast):
        fail(f"{a.fast}: no such binary; run `cargo build --release --example fast_frame`")
    if a.rounds < 1:
        fail(f"--rounds {a.rounds}: at least one round")
    modes = a.modes.split(",")
    for m in modes:
        if m not in ("phong", "gouraud", "flat"):
            fail(f"--modes: {m!r} is not one of phong, gouraud, flat")
    machine = host()
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    if not a.json:
        print(f"{started}; host: {describe(machine)}", flush=True)
    rounds = []
    for r in range(a.rounds):
        row = {"pyrender_ms": pyrender_ms(python)}
        for m in modes:
            row[m] = fast_ms(a.fast, m, a.image)
        rounds.append(row)
        if not a.json:
            cells = "  ".join(f"{m} {row[m]:.2f} ms ({row['pyrender_ms'] / row[m]:.1f}x)" for m in modes)
            print(f"round {r + 1:2}: pyrender {row['pyrender_ms']:.2f} ms  {cells}", flush=True)
    summary = {}
    for m in modes:
        ratios = [row["pyrender_ms"] / row[m] for row in rounds]
        summary[m] = {
            "median_ms": statistics.median(row[m] for row in rounds),
            "ratio_median": statistics.median(ratios),
            "ratio_min": min(ratios),
            "ratio_max": max(ratios),
            "rounds_at_30x": sum(x >= 30 for x in ratios),
        }
    py = statistics.median(row["pyrender_ms"] for row in rounds)
    if a.json:
        print(json.dumps({"started": started, "host": machine, "rounds": rounds,
                          "pyrender_median_ms": py, "image": a.image, "modes": summary}))
        return
    print(f"pyrender: median {py:.2f} ms over {len(rounds)} rounds; fast frames into {a.image} images")
    for m, s in summary.items():
        print(f"{m}: median {s['median_ms']:.2f} ms; x pyrender, per round: median {s['ratio_median']:.1f}x "
              f"(range {s['ratio_min']:.1f}-{s['ratio_max']:.1f}x), {s['rounds_at_30x']} of {len(rounds)} rounds at 30x or more")


if __name__ == "__main__":
    main()

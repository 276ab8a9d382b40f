#!/usr/bin/env python3
"""Split a `perf record` profile of one function by the functions inlined into it.

`perf report` attributes every sample of an inlined function to its outermost caller (the whole
tile loop of the fast path is one symbol, `tile_avx2`), and `--sort srcline` gives the innermost
source line without saying which caller it was inlined into. This script resolves each sampled
address's whole inline chain with `addr2line -i` and sums the samples by the function called
directly from an anchor function (default `tile_row`): visibility, prepare_all, shading,
write_tile, ... With `--within NAME`, it sums instead by the source line inside NAME at which
each sample's chain leaves it (the call site or statement of NAME that the time is under).

    perf record -F 4000 -o /tmp/p.data target/release/examples/fast_frame 300 phong reused peer f32
    scripts/perf_inlined.py /tmp/p.data target/release/examples/fast_frame --symbol tile_avx2
    scripts/perf_inlined.py /tmp/p.data BIN --symbol tile_avx2 --within shading

Percentages are of all the profile's samples (every symbol), so the figures of two runs of the
script on one profile add up. Needs `perf`, `nm` and `addr2line` (binutils); the binary must have
debug information (the release profile keeps `debug = 1`).
"""

import argparse
import collections
import re
import subprocess
import sys


def run(cmd):
    return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout


def short(name):
    """The last path segment of a demangled function name, generics removed."""
    name = re.sub(r"<[^<>]*>", "", re.sub(r"<[^<>]*>", "", name))
    return name.split("::")[-1].strip()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("data", help="perf.data file")
    ap.add_argument("binary", help="the profiled binary (with debug information)")
    ap.add_argument("--symbol", required=True, help="substring of the sampled symbol to split")
    ap.add_argument("--anchor", default="tile_row", help="split by the callees of this function")
    ap.add_argument("--within", help="split by source line inside this function instead")
    ap.add_argument("--top", type=int, default=25, help="rows to print")
    a = ap.parse_args()

    # Samples: runtime address, symbol and offset (a PIE binary is loaded at some base).
    lines = run(["perf", "script", "-i", a.data, "-F", "ip,sym,symoff"]).splitlines()
    total = 0
    hits = []  # (ip, symbol, offset)
    for ln in lines:
        parts = ln.split(None, 1)
        if len(parts) < 2:
            continue
        total += 1
        m = re.match(r"(.*)\+0x([0-9a-f]+)$", parts[1].strip())
        if m and a.symbol in m.group(1):
            hits.append((int(parts[0], 16), m.group(1), int(m.group(2), 16)))
    if not hits:
        sys.exit(f"no samples in a symbol containing {a.symbol!r}")

    # The load base: the one that puts a sample at a symbol's start + offset on a page boundary.
    starts = collections.defaultdict(list)
    for ln in run(["nm", "-C", a.binary]).splitlines():
        p = ln.split(None, 2)
        if len(p) == 3 and a.symbol in p[2]:
            starts[p[2].split("::h")[0]].append(int(p[0], 16))
    # Candidates from the first samples; the true base is common to all of them.
    votes = collections.Counter()
    for ip, sym, off in hits[:64]:
        for s in starts.get(sym, []):
            if (ip - off - s) % 4096 == 0:
                votes[ip - off - s] += 1
    if not votes:
        sys.exit("could not find the binary's load base (is it the profiled binary?)")
    base = votes.most_common(1)[0][0]

    counts = collections.Counter(ip - base for ip, _, _ in hits)
    addrs = sorted(counts)
    out = run(["addr2line", "-a", "-i", "-f", "-C", "-e", a.binary] + [hex(x) for x in addrs])
    chains, cur, it = {}, None, iter(out.splitlines())
    for ln in it:
        if ln.startswith("0x"):
            cur = int(ln, 16)
            chains[cur] = []
        else:
            chains[cur].append((short(ln), next(it, "").rsplit("/", 1)[-1]))

    split = collections.Counter()
    target = a.within or a.anchor
    for addr, c in counts.items():
        chain = chains.get(addr, [])  # innermost first: (function, location in it)
        names = [f for f, _ in chain]
        if target not in names:
            split[f"(outside {target})"] += c
            continue
        k = names.index(target)
        if a.within:
            split[chain[k][1]] += c  # where the chain leaves `within`
        else:
            split[names[k - 1] if k > 0 else f"{a.anchor} itself"] += c

    print(f"{len(hits)} of {total} samples in {a.symbol!r} ({100 * len(hits) / total:.1f}%)")
    for key, c in split.most_common(a.top):
        print(f"{100 * c / total:6.2f}%  {key}")


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""The stream's speed against error as a picture (Debian's python3 with matplotlib), drawn
from the tables of docs/streaming.md, which px_stream_sweep and tools/stream-e2e.sh printed:

  stream_plots.py docs/streaming.md OUT.png

Left: bits per point against position quantization bits (200k and 1M points of the default
scene; the display-aware level as single points at its bits). Middle: SSIM of the EIA against
the unquantized frame, the same axes. Right: frames per second received and decoded against
points per frame, live (encoded as sent) and pre-encoded (`serve --pre-encoded`), log x.
"""
import re
import sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt


def tables(md):
    """Every Markdown table of the file: (the paragraph line before it, header cells, rows)."""
    out, lines = [], md.splitlines()
    i = 0
    while i < len(lines):
        if lines[i].startswith("| ") and i + 1 < len(lines) and lines[i + 1].startswith("| ---"):
            title = next((lines[j] for j in range(i - 1, -1, -1) if lines[j].strip()), "")
            head = [c.strip() for c in lines[i].strip("|").split("|")]
            rows, i = [], i + 2
            while i < len(lines) and lines[i].startswith("|"):
                rows.append([c.strip() for c in lines[i].strip().strip("|").split("|")])
                i += 1
            out.append((title, head, rows))
        else:
            i += 1
    return out


def number(s):
    m = re.search(r"-?[\d,]*\.?\d+", s.replace("**", ""))
    return float(m.group(0).replace(",", "")) if m else None


def sweep(t):
    """(bits, bits/point, SSIM) of the plain rows, and the same of the display-aware rows."""
    _, head, rows = t
    bpp = head.index("bits/point")
    plain, aware = [], []
    for r in rows:
        if r[0].startswith("display-aware"):
            bits = number(re.search(r"\((\d+) bits", r[0]).group(1))
            aware.append((bits, number(r[bpp]), number(r[-1])))
        else:
            plain.append((number(r[0]), number(r[bpp]), number(r[-1])))
    return plain, aware


def main(md_path, out):
    ts = tables(open(md_path).read())
    by_title = {t[0]: t for t in ts}
    s200 = sweep(by_title["200,000 points:"])
    s1m = sweep(by_title["1,000,000 points (speed 10):"])
    e2e = next(t for t in ts if t[1][:2] == ["points", "source"])
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(15, 4.6))
    for (plain, aware), label, col in ((s200, "200k points", "C0"), (s1m, "1M points", "C1")):
        a.plot([p[0] for p in plain], [p[1] for p in plain], "o-", color=col, label=label)
        a.plot([p[0] for p in aware], [p[1] for p in aware], "s", color=col, mfc="none", ms=9,
               label=label + ", display-aware (per frame point)")
        b.plot([p[0] for p in plain], [p[2] for p in plain], "o-", color=col, label=label)
        b.plot([p[0] for p in aware], [p[2] for p in aware], "s", color=col, mfc="none", ms=9,
               label=label + ", display-aware")
    a.axhline(8.8, color="grey", ls="--", lw=1)
    a.text(8.1, 9.3, "PCL octree anchor, 1.1 B/point", color="grey", fontsize=8)
    a.set(xlabel="position quantization bits", ylabel="bits per point (of the frame's points)",
          title="Size: sequential Draco, colour and radius included")
    b.set(xlabel="position quantization bits", ylabel="SSIM of the EIA (MVR, paper display)",
          title="Error against the unquantized frame")
    for ax in (a, b):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    series = {}
    for r in e2e[2]:
        if "display-aware" in r[1]:
            continue
        series.setdefault(r[1], []).append((number(r[0]), number(r[4])))
    for name, pts in sorted(series.items()):
        pts.sort()
        c.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=name)
    c.axhline(30, color="grey", ls="--", lw=1)
    c.text(1.1e5, 31, "goal: 30 fps at 200k points", color="grey", fontsize=8)
    c.set_xscale("log")
    c.set(xlabel="points per frame", ylabel="frames per second decoded (client)",
          title="End to end on loopback, 2 shared cores", ylim=(0, 36))
    c.grid(alpha=0.3, which="both")
    c.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])

#!/usr/bin/python3
"""The stream's speed against error as a picture (Debian's python3 with matplotlib), drawn
from the tables of docs/streaming.md, which px_stream_sweep, px_stream_stages and
tools/stream-e2e.sh printed, for every format version the tables hold:

  stream_plots.py docs/streaming.md OUT.png

Top left: bits per point against position quantization bits (version 1's Draco frames, 200k
and 1M points of the default scene; the display-aware level as single points at its bits).
Top middle: SSIM of the EIA against the unquantized frame, the same axes. Top right: frames
per second decoded against points sent a frame, end to end: version 1 live and pre-encoded,
and the chunked versions' runs (version 1 beside them, Draco chunks, zstd chunks), log x.
Bottom left and middle: the chunked versions' codecs (px_stream_stages --codecs): decode and
encode ms a frame against bytes a point sent, per points sent. Bottom right: the wall
(px_stream_stages --wall): the share of the points sent that each tile's panel decodes,
dropping the chunks outside its views, by chunk size and method.
"""
import re
import sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt


def tables(md):
    """Every Markdown table of the file: (the paragraph before it, its lines joined by spaces,
    header cells, rows)."""
    out, lines = [], md.splitlines()
    i = 0
    while i < len(lines):
        if lines[i].startswith("| ") and i + 1 < len(lines) and re.match(r"\| ?---", lines[i + 1]):
            j = i - 1
            while j >= 0 and not lines[j].strip():
                j -= 1
            para = []
            while j >= 0 and lines[j].strip() and not lines[j].startswith("|"):
                para.insert(0, lines[j].strip())
                j -= 1
            title = " ".join(para)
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


def e2e_chunked(ts):
    """(series, points sent, fps decoded) of the end-to-end tables with points made and sent
    apart (version 1 as measured beside the chunks, and versions 2 and 3), display-aware
    rows and walls left out."""
    out = []
    for title, head, rows in ts:
        if head[:3] != ["points made", "points sent", "source"] or "fps decoded" not in head:
            continue
        if "chunks decoded / skipped" in head:
            continue
        fps = head.index("fps decoded")
        for r in rows:
            src = r[2]
            if "display-aware" in src or "again" in src:
                continue
            # A row is version 1's where it or its table says so; the chunked versions'
            # rows name Draco chunks, else they are zstd's (the default codec).
            kind = ("Draco chunks" if "Draco chunks" in src else "zstd chunks" if "zstd" in src
                    else "Draco, version 1 (one message)" if "version 1" in src or "version 1" in title
                    else "zstd chunks")
            kind += ", pre-encoded" if "pre-encoded" in src else ", live"
            out.append((kind, number(r[1]), number(r[fps])))
    return out


def codecs(ts):
    """(codec family, points sent, encode ms, decode ms, bytes/point) of the codec tables."""
    out = []
    for title, head, rows in ts:
        if head[:3] != ["points made", "points sent", "codec"]:
            continue
        enc, dec, bpp = head.index("encode ms"), head.index("decode ms"), head.index("bytes/point sent")
        for r in rows:
            if "display-aware" in r[2]:
                continue
            family = re.sub(r",? ?(speed|level) -?\d+", "", r[2]).strip(", ")
            setting = re.search(r"(speed|level) -?\d+", r[2])
            out.append((family + (", " + setting.group(0) if setting else ""), number(r[1]),
                        number(r[enc]), number(r[dec]), number(r[bpp])))
    return out


def walls(ts):
    """(wall, chunk points, method, tile, share of the points decoded) of the wall tables."""
    out = []
    for title, head, rows in ts:
        if head[:4] != ["points made", "points sent", "chunk points", "tile"]:
            continue
        wall = re.search(r"(\d+ x \d+) wall", title)
        dec = head.index("points decoded")
        for r in rows:
            out.append(((wall.group(1) if wall else "?") + ", %dk made" % (number(r[0]) // 1000), number(r[2]), r[4].split(" ")[0], r[3],
                        number(r[dec]) / number(r[1])))
    return out


def main(md_path, out):
    ts = tables(open(md_path).read())
    by_title = {t[0]: t for t in ts}
    s200 = sweep(by_title["200,000 points:"])
    s1m = sweep(by_title["1,000,000 points (speed 10):"])
    e2e = next(t for t in ts if t[1][:2] == ["points", "source"])
    fig, ((a, b, c), (d, e, w)) = plt.subplots(2, 3, figsize=(17, 9.6))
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
          title="Size: version 1's Draco, colour and radius included")
    b.set(xlabel="position quantization bits", ylabel="SSIM of the EIA (MVR, paper display)",
          title="Error against the unquantized frame (version 1)")
    for ax in (a, b):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    series = {}
    for r in e2e[2]:
        if "display-aware" in r[1]:
            continue
        series.setdefault("version 1, " + r[1] + " (2026-12-17)", []).append((number(r[0]), number(r[4])))
    for name, pts in sorted(series.items()):
        pts.sort()
        c.plot([p[0] for p in pts], [p[1] for p in pts], "o--", alpha=0.6, label=name)
    chunked = {}
    for kind, sent, fps in e2e_chunked(ts):
        chunked.setdefault(kind, []).append((sent, fps))
    for name, pts in sorted(chunked.items()):
        pts.sort()
        c.plot([p[0] for p in pts], [p[1] for p in pts], "s", ms=7, label=name + " (2026-12-24)")
    c.axhline(30, color="grey", ls="--", lw=1)
    c.text(1.1e5, 31, "goal: 30 fps", color="grey", fontsize=8)
    c.set_xscale("log")
    c.set(xlabel="points sent per frame", ylabel="frames per second decoded (client)",
          title="End to end on loopback, 2 shared cores", ylim=(0, 36))
    c.grid(alpha=0.3, which="both")
    c.legend(fontsize=7)
    rows = codecs(ts)
    families = sorted({r[0] for r in rows})
    for i, fam in enumerate(families):
        pts = sorted((r[1], r[2], r[3], r[4]) for r in rows if r[0] == fam)
        marker = "o^sDv<>"[i % 7]
        d.plot([p[3] for p in pts], [p[2] for p in pts], marker + "-", label=fam)
        e.plot([p[3] for p in pts], [p[1] for p in pts], marker + "-", label=fam)
    for ax, what in ((d, "decode"), (e, "encode")):
        ax.set(xlabel="bytes a point sent", ylabel=what + " ms a frame (both cores)", yscale="log",
               title="Versions 2 and 3: " + what + " (200k, 500k, 1M points)")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    groups = {}
    for wall, chunk, method, tile, share in walls(ts):
        groups.setdefault((wall, chunk, method), []).append(share)
    labels = sorted(groups, key=lambda k: (k[0], -k[1], k[2]))
    w.barh(range(len(labels)), [100 * sum(groups[k]) / len(groups[k]) for k in labels], color="C2")
    for i, k in enumerate(labels):
        w.plot([100 * v for v in groups[k]], [i] * len(groups[k]), "k|", ms=10)
    w.set_yticks(range(len(labels)), ["%s, %d-point chunks, %s" % (k[0], k[1], k[2]) for k in labels], fontsize=7)
    w.set(xlabel="% of the points sent a tile decodes (bar: mean; ticks: tiles)", xlim=(0, 105),
          title="Version 3 on a wall: each tile's share decoded")
    w.grid(alpha=0.3, axis="x")
    fig.tight_layout()
    fig.savefig(out, dpi=100)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])

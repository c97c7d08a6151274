#!/usr/bin/env python3
"""docs/images/lidar/classes_legend.png: the colours of --color classification (the ASPRS LAS 1.4
classes in Potree's colours) and --color return, read from their one definition in
src/scene/color.cpp (class_color's table, return_color), so the picture cannot drift from them.
Usage: /usr/bin/python3 tools/docs/classes_legend.py [OUT.png]"""
import os
import re
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.patches import Rectangle

root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "docs/images/lidar/classes_legend.png")
src = open(os.path.join(root, "src/scene/color.cpp")).read()

rgb = r"pack_rgba\((\d+), (\d+), (\d+)\)"
named = {m.group(1): tuple(int(v) for v in m.group(2, 3, 4))
         for m in re.finditer(r"(k\w+) = " + rgb, src[src.index("Rgba8 class_color("):])}
table = src[src.index("kTable[23] = {"):src.index("};", src.index("kTable[23] = {"))]
classes = []
for m in re.finditer(r"^\s+(k\w+|" + rgb + r"),\s+// (\d+) (.+)$", table, re.M):
    colour = named[m.group(1)] if m.group(1) in named else tuple(int(v) for v in m.group(2, 3, 4))
    classes.append((int(m.group(5)), m.group(6), colour))
assert [c[0] for c in classes] == list(range(23)), "class_color's table changed shape: update this script"
default = named["kDefault"]
returns = [(m.group(1), tuple(int(v) for v in m.group(2, 3, 4)))
           for m in re.finditer(r"case ReturnKind::(\w+): return " + rgb, src)]
assert len(returns) == 5, "return_color changed shape: update this script"

rows = len(classes) + 1
fig, ax = plt.subplots(figsize=(8.2, 0.3 * rows + 0.8), dpi=110)
ax.set_xlim(0, 8.2)
ax.set_ylim(-0.4, rows + 0.4)
ax.axis("off")


def swatch(x, y, colour, label):
    ax.add_patch(Rectangle((x, y - 0.4), 0.55, 0.8, fc=tuple(v / 255 for v in colour), ec="#333333", lw=0.6))
    ax.text(x + 0.7, y, label, va="center", fontsize=9)


ax.text(0.1, rows, "--color classification (Potree's colours)", fontsize=10, weight="bold", va="center")
for i, (code, name, colour) in enumerate(classes):
    swatch(0.1, rows - 1 - i, colour, f"{code:>2}  {name}")
swatch(0.1, rows - 1 - len(classes), default, "23-255 (and 8, 12)  reserved, user defined")
ax.text(5.0, rows, "--color return", fontsize=10, weight="bold", va="center")
for i, (kind, colour) in enumerate(returns):
    swatch(5.0, rows - 1 - i, colour, {"Unset": "unset (0, or past the count)"}.get(kind, kind.lower()))
os.makedirs(os.path.dirname(out), exist_ok=True)
fig.savefig(out, bbox_inches="tight")
print(out)

#!/usr/bin/env python3
"""docs/images/architecture.png: the frame loop of docs/architecture.md as boxes and arrows.
Usage: /usr/bin/python3 tools/docs/architecture.py [OUT.png]"""
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.patches import FancyBboxPatch

out = sys.argv[1] if len(sys.argv) > 1 else "docs/images/architecture.png"
fig, ax = plt.subplots(figsize=(12, 6.2), dpi=110)
ax.set_xlim(0, 12)
ax.set_ylim(0, 6.2)
ax.axis("off")


def box(x, y, w, h, title, lines, color, dashed=False):
    ax.add_patch(FancyBboxPatch((x, y), w, h, boxstyle="round,pad=0.04", fc=color, ec="#333333",
                                lw=1.2, ls="--" if dashed else "-"))
    ax.text(x + w / 2, y + h - 0.22, title, ha="center", va="top", fontsize=10.5, weight="bold")
    ax.text(x + w / 2, y + h - 0.55, "\n".join(lines), ha="center", va="top", fontsize=8.3, linespacing=1.35)


def arrow(x0, y0, x1, y1, label=""):
    ax.annotate("", xy=(x1, y1), xytext=(x0, y0), arrowprops=dict(arrowstyle="->", lw=1.4, color="#333333"))
    if label:
        ax.text((x0 + x1) / 2, (y0 + y1) / 2 + 0.12, label, ha="center", fontsize=8, color="#333333")


src, rend, out_c, gpu = "#dbe9f6", "#fde9c9", "#dff0d8", "#efe3f6"
box(0.2, 3.3, 2.6, 2.6, "FrameSource", ["src/source", "default scene (animated)", "still file", "file sequence (dir, glob)",
                                        "io/: PLY, Draco, PCD, LAS, VDB", "scene/: radii, colours"], src)
box(0.2, 0.5, 2.6, 2.3, "network stream", ["src/stream: StreamSource", "(serve -> --connect)", "the newest frame wins",
                                           "one more FrameSource"], src)
box(3.4, 3.3, 2.2, 2.6, "FramePlacer", ["placement (--fit) once", "per stream, from frame 0", "a still file loaded once,",
                                        "turned for bench", "-> display-space points"], src)
box(6.2, 2.3, 3.0, 3.6, "FrameRenderer", ["src/render/frame_renderer.h", "owns, frame to frame:", "display, RenderSettings",
                                          "(method, S, LOD policy), LOD builder", "workspaces, previous frame (holes)",
                                          "EIA, views if kept", "MVR: splat every view; warping:",
                                          "plan_warp once (WarpPlan), run", "here or by the backend (FrameJob);",
                                          "views written under their lenses"], rend)
box(9.8, 4.2, 2.0, 1.7, "commands", ["render: PNG, report", "bench: frame times", "eval: SSIM, pictures", "quilt, serve, ..."], out_c)
box(9.8, 2.3, 2.0, 1.6, "window", ["parallax view:", "LiveRenderer's thread;", "shows the newest EIA"], out_c)
box(6.2, 0.2, 3.0, 1.5, "GL backend", ["src/gl: every method's stages as", "compute shaders, by the same plan;", "EIA stays on the GPU"], gpu)
arrow(2.8, 4.6, 3.4, 4.6, "clouds")
arrow(2.8, 1.6, 3.4, 3.6)
arrow(5.6, 4.6, 6.2, 4.6, "points")
arrow(9.2, 5.0, 9.8, 5.0, "EIA")
arrow(9.2, 3.1, 9.8, 3.1, "EIA")
arrow(7.7, 2.3, 7.7, 1.7, "")
ax.text(7.85, 1.95, "--backend", fontsize=8, color="#333333")
ax.text(10.8, 1.6, "FrameReport per frame:\nstages, points,\nholes, LOD levels", ha="center", va="top", fontsize=8.5, style="italic")
fig.savefig(out, bbox_inches="tight")
print("wrote", out)

#!/usr/bin/python3
"""Pictures and numbers for docs/large-scans.md (Debian's python3 with numpy, matplotlib):

  large_scans.py plot LARGE-SCANS.json OUT.png
      Time from render's start to the frame (load, radii or attributes, the level of detail or
      the out-of-core passes) and peak memory against points (log-log), before and after,
      from tools/large-scan-bench.sh's JSON.
  large_scans.py ssim A/eia.png B/eia.png VIEWS_X VIEWS_Y [HEATMAP.png]
      Every view of two EIAs of the same display (lenses of VIEWS_X x VIEWS_Y pixels) compared:
      SSIM of the views' luminance (7 x 7 Gaussian windows of sigma 1.5), mean and min; with
      HEATMAP, the per-view SSIM as an image of the grid.
"""
import json
import sys

import numpy as np


def read_png(path):
    import matplotlib.image as mpimg
    img = mpimg.imread(path)
    if img.dtype != np.uint8:
        img = (img * 255.0 + 0.5).astype(np.float64)
    return img[..., :3].astype(np.float64)


def views_of(eia, vx, vy):
    """The views of an EIA: lens (i, j) holds pixel (i, j) of every view, view (a, b) at
    lens pixel (a, b); views[b, a] is an array of lenses_y x lenses_x pixels."""
    h, w, _ = eia.shape
    ly, lx = h // vy, w // vx
    e = eia[: ly * vy, : lx * vx]
    lum = 0.299 * e[..., 0] + 0.587 * e[..., 1] + 0.114 * e[..., 2]
    return lum.reshape(ly, vy, lx, vx).transpose(1, 3, 0, 2)  # [b, a, j, i]


def ssim_maps(x, y):
    """SSIM of each view pair (x, y: [..., h, w]), 7 x 7 Gaussian windows (sigma 1.5), edges
    reflected; the mean over the view's pixels."""
    g = np.exp(-0.5 * ((np.arange(7) - 3) / 1.5) ** 2)
    g /= g.sum()

    def blur(a):
        pad = np.pad(a, [(0, 0)] * (a.ndim - 2) + [(3, 3), (3, 3)], mode="reflect")
        t = sum(g[k] * pad[..., k : k + a.shape[-2], :] for k in range(7))
        return sum(g[k] * t[..., :, k : k + a.shape[-1]] for k in range(7))

    c1, c2 = (0.01 * 255) ** 2, (0.03 * 255) ** 2
    mx, my = blur(x), blur(y)
    sxx, syy, sxy = blur(x * x) - mx * mx, blur(y * y) - my * my, blur(x * y) - mx * my
    s = ((2 * mx * my + c1) * (2 * sxy + c2)) / ((mx * mx + my * my + c1) * (sxx + syy + c2))
    return s.mean(axis=(-2, -1))


def cmd_ssim(a, b, vx, vy, heat=None):
    va, vb = views_of(read_png(a), vx, vy), views_of(read_png(b), vx, vy)
    s = ssim_maps(va, vb)
    print(json.dumps({"views": int(s.size), "ssim_mean": round(float(s.mean()), 4), "ssim_min": round(float(s.min()), 4)}))
    if heat:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(5, 4.2))
        im = ax.imshow(s, cmap="viridis", vmin=min(0.9, float(s.min())), vmax=1.0)
        ax.set_xlabel("view column a")
        ax.set_ylabel("view row b")
        ax.set_title("SSIM per view")
        fig.colorbar(im, ax=ax)
        fig.tight_layout()
        fig.savefig(heat, dpi=110)


def cmd_plot(path, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = [r for r in json.load(open(path)) if "stages" in r]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    styles = {"before": ("tab:red", "o", "before (k-NN radii, PCL octree)"),
              "after": ("tab:blue", "s", "after (radii from cells, sort by chunks)"),
              "ooc-build": ("tab:green", "^", "out of core, building the cache"),
              "ooc-cached": ("tab:purple", "v", "out of core, from the cache")}
    for variant, (color, marker, label) in styles.items():
        rs = sorted((r for r in rows if r["variant"] == variant), key=lambda r: r["points"])
        if not rs:
            continue
        n = [r["points"] for r in rs]
        pre = ("load", "attributes", "radii", "lod", "bounds", "cells", "sums", "cache read", "cache write")
        first = [sum(r["stages"].get(k, 0) for k in pre) / 1000 for r in rs]
        ax1.plot(n, first, marker=marker, color=color, label=label, linestyle="-" if len(rs) > 1 else "none")
        ax2.plot(n, [r["peak_kib"] / 1024 for r in rs], marker=marker, color=color, label=label,
                 linestyle="-" if len(rs) > 1 else "none")
    ns = sorted({r["points"] for r in rows})
    ax1.plot(ns, [n / 1e7 for n in ns], color="grey", linestyle=":", label="10 M points/s (the goal)")
    ax1.set_ylim(bottom=0.01)
    ax2.plot(ns, [1.5 * 15 * n / 2**20 for n in ns], color="grey", linestyle=":", label="1.5 x the point data (the goal)")
    for ax, title, ylabel in ((ax1, "Time to the frame (load, radii, level of detail)", "seconds"), (ax2, "Peak resident memory", "MiB")):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("points in the file")
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    if len(sys.argv) >= 4 and sys.argv[1] == "plot":
        cmd_plot(sys.argv[2], sys.argv[3])
    elif len(sys.argv) >= 6 and sys.argv[1] == "ssim":
        cmd_ssim(sys.argv[2], sys.argv[3], int(sys.argv[4]), int(sys.argv[5]), sys.argv[6] if len(sys.argv) > 6 else None)
    else:
        sys.exit(__doc__)

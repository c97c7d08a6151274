#!/usr/bin/python3
"""Figures for README.md and docs/ (Debian's python3 with matplotlib and numpy).

  figures.py geometry OUT.png              the display model and the EIA mapping
  figures.py hero RENDER_DIR OUT.png       an EIA crop next to three of its views
  figures.py methods OUT.png VIEW TITLE DIR...  one view by each method (DIR/<method>/VIEW)
                                           beside the first (the ground truth), with
                                           difference maps and SSIM (scikit-image)
  figures.py side-by-side OUT.png VIEW TITLE LABEL=DIR...  one view from each DIR (DIR/VIEW),
                                           side by side under its LABEL (before and after)
  figures.py robustness DIR OUT.png        hard cases (docs/robustness.md) from the views the
                                           tests write with PX_ROBUSTNESS_FIGURES=DIR
  figures.py scaling DIR OUT.png           frame time against points, EIA pixels and views
                                           (log-log, median with p10-p90 bars, the floor),
                                           from the bench JSON of tools/bench-scaling.sh
  figures.py scaling-table DIR             the same as Markdown tables on stdout
  figures.py frontier OUT.png LABEL=speed_vs_error.csv...  ms a frame against mean SSIM of
                                           eval's cases, fast and high joined over their
                                           reference scales, one panel a scene
  figures.py banding OUT.png LABEL=METHOD:quality.json...  mean SSIM of each column and
                                           row of views, one curve a METHOD of an eval run
                                           (the same renders scored against ground truths
                                           supersampled 4 x 4 and 8 x 8: the banding)
Run through tools/make-doc-figures.sh, which renders what the pictures show first (the
scaling ones through tools/bench-scaling.sh).
"""
import glob
import json
import os
import sys
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.patches import Rectangle


def geometry(out):
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 5.6), gridspec_kw={"width_ratios": [1.35, 1]})
    # (a) Top view, X right, Z towards the viewer (up the page). Not to scale: the paper's
    # D = 2 m is 6 panel widths; drawn D = 2.2 W.
    W, D, n = 1.0, 2.2, 7
    half = 0.8  # D tan(theta / 2), drawn
    ax.plot([-W / 2, W / 2], [0, 0], color="k", lw=3)
    ax.text(W / 2 + 0.08, 0.03, "lens array = ZPP\nZ = 0, width W", va="bottom", fontsize=9)
    ts = [half * (2 * (a + 0.5) / n - 1) for a in range(n)]
    ax.plot(ts, [D] * n, "o", color="tab:blue")
    ax.text(-1.4, D + 0.45, "cameras at Z = D:  $t_x(a) = D\\tan(\\theta/2)(2(a+\\frac{1}{2})/n_x - 1)$", va="center", fontsize=9)
    for t, c in ((ts[0], "tab:orange"), (ts[-1], "tab:green")):
        ax.plot([t, -W / 2], [D, 0], color=c, lw=0.8)
        ax.plot([t, W / 2], [D, 0], color=c, lw=0.8)
    ax.text(ts[0] - 0.05, D + 0.12, "a = 0", ha="center", fontsize=9, color="tab:orange")
    ax.text(ts[-1] + 0.05, D + 0.12, f"a = {n - 1}", ha="center", fontsize=9, color="tab:green")
    P = (0.1, -0.55)  # a point behind the panel
    ax.plot(*P, "s", color="tab:red")
    ax.text(P[0] - 0.08, P[1] - 0.05, "P = (X, Z), Z < 0\nz = D - Z", fontsize=9, color="tab:red", va="top", ha="right")
    xs = []
    for t, c in ((ts[0], "tab:orange"), (ts[-1], "tab:green")):
        x = t + (P[0] - t) * D / (D - P[1])
        xs.append(x)
        ax.plot([t, P[0]], [D, P[1]], color=c, ls="--", lw=1)
        ax.plot(x, 0, "v", color=c)
    ax.annotate("", xy=(xs[1], -0.09), xytext=(xs[0], -0.09), arrowprops=dict(arrowstyle="<->"))
    ax.text(0.45, -0.3, "$x_s(b) - x_s(a) = (t_b - t_a)(1 - D/z)$", ha="left", va="top", fontsize=9)
    ax.text(-1.35, 1.1, "in front: Z > 0, $q < 0$\nbehind: Z < 0, $q > 0$\n$q = -Z D/(D - Z)$\n$u = (x_s/W + \\frac{1}{2}) L_x$", fontsize=9)
    ax.set_xlim(-1.45, 1.9)
    ax.set_ylim(-0.95, D + 0.65)
    ax.set_aspect("equal")
    ax.set_xlabel("X (right)")
    ax.set_ylabel("Z (towards the viewer)")
    ax.set_title("(a) camera array and off-axis frustums, top view (not to scale)", fontsize=10)

    # (b) EIA mapping: 2 x 2 lenses of 3 x 3 pixels; each pixel labelled with its view (a, b).
    r = 3
    for j in range(2 * r):
        for i in range(2 * r):
            a, b = r - 1 - i % r, r - 1 - j % r
            l, m = i // r, j // r
            shade = 0.55 + 0.15 * ((l + m) % 2)
            bx.add_patch(Rectangle((i, -j - 1), 1, 1, facecolor=plt.cm.viridis((a * r + b) / (r * r - 1)), alpha=shade, edgecolor="white"))
            bx.text(i + 0.5, -j - 0.5, f"V({a},{b})\n({l},{m})", ha="center", va="center", fontsize=7.5, color="white")
    for k in range(3):
        bx.plot([k * r, k * r], [0, -2 * r], color="k", lw=2.5)
        bx.plot([0, 2 * r], [-k * r, -k * r], color="k", lw=2.5)
    bx.set_xlim(-0.2, 2 * r + 0.2)
    bx.set_ylim(-2 * r - 1.4, 0.3)
    bx.set_aspect("equal")
    bx.axis("off")
    bx.text(0, -2 * r - 0.5, "EIA(i, j) = V(a, b)(l, m):  l = i div r_x,  a = r_x - 1 - (i mod r_x)\n"
            "(rows likewise). Each lens image is inverted: view a = 0 (the left camera)\nsits at the right of every lens.", fontsize=8.5, va="top")
    bx.set_title("(b) EIA: 2 x 2 lenses of 3 x 3 pixels (views)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


def hero(render_dir, out):
    img = lambda name: plt.imread(f"{render_dir}/{name}")
    eia = img("eia.png")
    h, w = eia.shape[:2]
    # A crop of 6 x 3 lenses (480 x 240 px) around the panel's centre.
    cy, cx = h // 2 - 120, w // 2 - 240
    crop = eia[cy:cy + 240, cx:cx + 480]
    views = [("view_0_0.png", "view (0, 0): top left"), ("view_40_40.png", "view (40, 40): centre"), ("view_79_79.png", "view (79, 79): bottom right")]
    fig = plt.figure(figsize=(13, 4.6))
    gs = fig.add_gridspec(2, 4, width_ratios=[1.2, 1.2, 1, 1])
    ax = fig.add_subplot(gs[:, :2])
    ax.imshow(crop, interpolation="nearest")
    ax.set_title(f"EIA {w} x {h}, a crop of 6 x 3 lenses (80 x 80 px each)", fontsize=10)
    ax.axis("off")
    for k, (name, title) in enumerate(views):
        vx = fig.add_subplot(gs[k // 2, 2 + k % 2])
        vx.imshow(img(name), interpolation="nearest")
        vx.set_title(title + " (48 x 27)", fontsize=9)
        vx.axis("off")
    fx = fig.add_subplot(gs[1, 3])
    a, b = img(views[0][0]), img(views[2][0])
    fx.imshow(np.abs(a[..., :3] - b[..., :3]).mean(axis=2), cmap="magma", interpolation="nearest")
    fx.set_title("|(0,0) - (79,79)|: parallax", fontsize=9)
    fx.axis("off")
    fig.tight_layout()
    fig.savefig(out, dpi=100)


def methods(out, view, title, dirs):
    from skimage.metrics import structural_similarity
    names = [d.rstrip("/").split("/")[-1] for d in dirs]
    imgs = [plt.imread(f"{d}/{view}")[..., :3] for d in dirs]
    luma = lambda im: (im[..., 0] * 0.299 + im[..., 1] * 0.587 + im[..., 2] * 0.114) * 255
    n = len(imgs)
    fig, axes = plt.subplots(2, n, figsize=(3.2 * n, 4.2))
    for k, (name, im) in enumerate(zip(names, imgs)):
        axes[0, k].imshow(im, interpolation="nearest")
        if k == 0:
            axes[0, k].set_title(f"{name} (ground truth)", fontsize=9)
            axes[1, k].axis("off")
        else:
            s = structural_similarity(luma(imgs[0]), luma(im), gaussian_weights=True, sigma=1.5,
                                      use_sample_covariance=False, data_range=255)
            axes[0, k].set_title(f"{name}: SSIM {s:.4f}", fontsize=9)
            axes[1, k].imshow(np.abs(im - imgs[0]).mean(axis=2), cmap="magma", vmin=0, vmax=0.25, interpolation="nearest")
            axes[1, k].set_title(f"|{name} - {names[0]}| (x4)", fontsize=8)
        axes[0, k].axis("off")
        axes[1, k].axis("off")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


def side_by_side(out, view, title, runs):
    labels = [r.rsplit("=", 1)[0] for r in runs]
    imgs = [plt.imread(f"{r.rsplit('=', 1)[1]}/{view}")[..., :3] for r in runs]
    fig, axes = plt.subplots(1, len(imgs), figsize=(4.4 * len(imgs), 2.9))
    for ax, label, im in zip(np.atleast_1d(axes), labels, imgs):
        ax.imshow(im, interpolation="nearest")
        ax.set_title(label, fontsize=9)
        ax.axis("off")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


def robustness(d, out):
    """Two hard cases of tests/hard/depth_test.cpp, three views by each path."""
    cases = [("one_mm", "Surfaces 1 mm apart at the panel, seen from 2 m (red 0.5 mm in front, blue 0.5 mm behind)"),
             ("deep", "From 2 cm off the camera plane (red speck) to 10 km (yellow 9 km, blue 10 km); green on the panel")]
    paths = [("mvr", "MVR"), ("lod", "MVR, level of detail"), ("mdibr", "MDIBR")]
    views = [(0, 0), (2, 2), (4, 4)]
    fig, axes = plt.subplots(len(cases), len(paths) * len(views), figsize=(15, 3.5))
    for r, (name, title) in enumerate(cases):
        for p, (path, label) in enumerate(paths):
            for v, (a, b) in enumerate(views):
                ax = axes[r, p * len(views) + v]
                ax.imshow(plt.imread(f"{d}/{name}_{path}_{a}_{b}.png"), interpolation="nearest")
                ax.set_title(f"{label}\nview ({a}, {b})", fontsize=8)
                ax.set_xticks([])
                ax.set_yticks([])
        axes[r, 0].set_ylabel(name, fontsize=9)
        fig.text(0.5, 0.97 - r * 0.49, title, ha="center", fontsize=9.5)
    fig.tight_layout(rect=(0, 0, 1, 0.95), h_pad=3)
    fig.savefig(out, dpi=100)


# The three sweeps of tools/bench-scaling.sh: file prefix, x of each case, axis label, tick label.
SWEEPS = [
    ("points", lambda j: j["points"], "points in the scene (EIA 3840 x 2160, 80 x 80 views)",
     lambda j: f"{j['points'] / 1e6:g}M" if j["points"] >= 1e6 else f"{j['points'] / 1e3:g}k"),
    ("eia", lambda j: j["display"]["panel_px"][0] * j["display"]["panel_px"][1], "EIA pixels (80 x 80 views, default scene)",
     lambda j: "{} x {}".format(*j["display"]["panel_px"])),
    ("grid", lambda j: j["display"]["views"][0] * j["display"]["views"][1], "views (EIA 3840 x 2160, default scene)",
     lambda j: "{} x {}".format(*j["display"]["views"])),
]


def scaling_cases(d):
    """{sweep: [(name, json), ...] sorted by the sweep's x}; memory.json (or None)."""
    sweeps = {}
    for prefix, x, _, _ in SWEEPS:
        cases = []
        for path in glob.glob(f"{d}/{prefix}-*.json"):
            with open(path) as f:
                cases.append((os.path.basename(path)[:-5], json.load(f)))
        sweeps[prefix] = sorted(cases, key=lambda c: x(c[1]))
    memory = None
    if os.path.exists(f"{d}/memory.json"):
        with open(f"{d}/memory.json") as f:
            memory = json.load(f)
    if not any(sweeps.values()):
        sys.exit(f"figures.py: no points-*.json, eia-*.json or grid-*.json in {d} (run tools/bench-scaling.sh)")
    return sweeps, memory


def scaling(d, out):
    sweeps, memory = scaling_cases(d)
    panels = len(SWEEPS) + (memory is not None)
    fig, axes = plt.subplots(1, panels, figsize=(4.6 * panels, 4.4))
    any_case = next(j for cases in sweeps.values() for _, j in cases)
    for ax, (prefix, x, label, tick) in zip(axes, SWEEPS):
        cases = [j for _, j in sweeps[prefix]]
        if not cases:
            ax.set_title(f"(no {prefix}-*.json)", fontsize=10)
            continue
        xs = np.array([x(j) for j in cases], dtype=float)
        med = np.array([j["frame_ms_median"] for j in cases])
        err = np.array([[m - j["frame_ms_p10"], j["frame_ms_p90"] - m] for m, j in zip(med, cases)]).T
        # The growth as a power of x: the least-squares slope in log-log (1: proportional).
        slope = np.polyfit(np.log(xs), np.log(med), 1)[0] if len(np.unique(xs)) > 1 else float("nan")
        ax.errorbar(xs, med, yerr=err, fmt="o-", color="tab:blue", capsize=3,
                    label=f"frame, median (p10-p90): $\\propto x^{{{slope:.2f}}}$")
        ax.plot(xs, [j["floor_ms"] for j in cases], "s--", color="tab:gray", label="floor (memcpy of the bytes)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xticks(xs)
        ax.set_xticklabels([tick(j) for j in cases], fontsize=8, rotation=20)
        ax.minorticks_off()
        ax.set_xlabel(label, fontsize=9)
        ax.set_ylabel("ms per frame", fontsize=9)
        ax.grid(True, which="major", alpha=0.3)
        ax.set_title("frame time against " + {"points": "points", "eia": "EIA pixels", "grid": "views"}[prefix], fontsize=10)
        ax.legend(fontsize=7.5, loc="center left")
    if memory is not None:
        ax = axes[-1]
        r = memory["rss_mb"]
        frames = np.arange(len(r["samples"])) * r["every"] + 1
        ax.plot(frames, r["samples"], "-", color="tab:green", label="resident memory")
        top = memory["peak_rss_mb"]
        ax.axhline(top, color="tab:red", ls="--", lw=1, label=f"peak {top:.0f} MB")
        ax.set_ylim(0, top * 1.15)
        ax.set_xlabel("timed frame", fontsize=9)
        ax.set_ylabel("MB", fontsize=9)
        ax.set_title(f"memory over {memory['frames']} frames (EIA {memory['display']['panel_px'][0]} x "
                     f"{memory['display']['panel_px'][1]})", fontsize=10)
        ax.legend(fontsize=7.5, loc="lower right")
    fig.suptitle(f"parallax bench: {any_case['method']}, supersample {any_case.get('supersample', any_case.get('ref_scale'))}, {any_case['frames']} timed "
                 f"frame(s) after {any_case['warmup']} warm-up, {any_case['threads']} threads, {any_case['machine']['cpu']}", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


def scaling_table(d):
    sweeps, memory = scaling_cases(d)

    def ms(v):
        return f"{v:,.0f}" if v >= 100 else f"{v:.1f}" if v >= 10 else f"{v:.2f}"

    def peak(j):  # the frames' peak (bench takes it before it measures the floor)
        return j["peak_rss_mb"]

    any_case = next(j for cases in sweeps.values() for _, j in cases)
    print(f"`parallax bench` ({any_case['method']}, supersample {any_case.get('supersample', any_case.get('ref_scale'))}, "
          f"{any_case['frames']} timed frame(s) after {any_case['warmup']} warm-up; {any_case['threads']} threads, "
          f"{any_case['machine']['cpu']})")
    titles = {"points": "Points (paper display: EIA 3840 x 2160, 80 x 80 views)",
              "eia": "EIA size (default scene, 80 x 80 views)",
              "grid": "View grid (default scene, EIA 3840 x 2160)"}
    for prefix, _, _, _ in SWEEPS:
        if not sweeps[prefix]:
            continue
        print(f"\n{titles[prefix]}:\n")
        print("| case | points | EIA | views | frame ms median (p10-p90) | fps | floor ms | frame / floor | "
              "points splatted | peak RSS MB | RSS MB first / last | main stages (ms) |")
        print("| --- | ---: | --- | --- | --- | ---: | ---: | ---: | ---: | ---: | --- | --- |")
        for name, j in sweeps[prefix]:
            disp = j["display"]
            stages = sorted(j["stages"].items(), key=lambda kv: -kv[1])[:3]
            rss = j.get("rss_mb")
            print(f"| {name} | {j['points']:,} | {disp['panel_px'][0]} x {disp['panel_px'][1]} | "
                  f"{disp['views'][0]} x {disp['views'][1]} | {ms(j['frame_ms_median'])} "
                  f"({ms(j['frame_ms_p10'])}-{ms(j['frame_ms_p90'])}) | {j['fps']:.2f} | {ms(j['floor_ms'])} | "
                  f"{j['frame_over_floor']:,.0f} x | {j['points_splatted']:,} | {peak(j):,.0f} | "
                  + (f"{rss['first']:,.0f} / {rss['last']:,.0f}" if rss else "-") + " | "
                  + ", ".join(f"{k} {ms(v)}" for k, v in stages) + " |")
    print("\nPeak RSS: bench's peak_rss_mb, the most resident memory up to the last frame (warm-up included; "
          "taken before the floor's buffers); RSS first / last: after the first and the last timed frame.")
    if memory is not None:
        r = memory["rss_mb"]
        print(f"\nResident memory over {memory['frames']} frames ({memory['input']}, EIA "
              f"{memory['display']['panel_px'][0]} x {memory['display']['panel_px'][1]}): {r['first']:,.0f} MB after the "
              f"first, {r['last']:,.0f} MB after the last, at most {r['max']:,.0f} MB (sampled every {r['every']} frames); "
              f"peak {peak(memory):,.0f} MB.")


def frontier(out, runs):
    import csv
    cols = min(3, len(runs))
    rows_n = (len(runs) + cols - 1) // cols
    fig, axes = plt.subplots(rows_n, cols, figsize=(6.2 * cols, 4.6 * rows_n), squeeze=False)
    for ax in axes.flat[len(runs):]:
        ax.axis("off")
    for ax, run in zip(axes.flat, runs):
        label, path = run.split("=", 1)
        rows = list(csv.DictReader(open(path)))
        families = {"mdibr fast (the default until 2026-12-25)": "mdibr", "mdibr high (the accurate setting)": "mdibr-high",
                    "prr (point retracing: the default)": "prr"}
        for name, base in families.items():
            pts = sorted((int(r["ref_scale"]), float(r["frame_ms"]), float(r["ssim_mean"]))
                         for r in rows if r["method"] == base or r["method"].startswith(base + "@"))
            if not pts:
                continue
            ax.plot([p[1] for p in pts], [p[2] for p in pts], "o-", label=name)
            for sc, ms, ss in pts:
                ax.annotate(f"S={sc}", (ms, ss), textcoords="offset points", xytext=(4, -10), fontsize=7)
        for r in rows:
            if r["method"] in ("dibr", "mdibr-noholes"):
                ax.plot(float(r["frame_ms"]), float(r["ssim_mean"]), "s", label=r["method"])
        ax.axhline(0.98, color="grey", ls="--", lw=0.8)
        ax.axvline(1000.0 / 30.0, color="grey", ls=":", lw=0.8)
        ax.text(1000.0 / 30.0, ax.get_ylim()[0], " 30 fps", fontsize=7, va="bottom")
        ax.set_xscale("log")
        ax.set_xlabel("ms a frame (eval: without scene and level of detail)")
        ax.set_ylabel("mean SSIM, all views at 48 x 27")
        ax.set_title(label)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(out, dpi=110)


def banding(out, runs):
    fig, axes = plt.subplots(1, 2, figsize=(12, 3.8))
    for run in runs:
        label, rest = run.split("=", 1)
        method, path = rest.split(":", 1)
        j = json.load(open(path))
        nx, ny = j["display"]["views"]
        s = np.zeros((ny, nx))
        for v in j["methods"][method]["views"]:
            s[v["b"], v["a"]] = v["ssim"]
        axes[0].plot(range(nx), s.mean(axis=0), label=f"{label} (mean {s.mean():.4f})")
        axes[1].plot(range(ny), s.mean(axis=1), label=label)
    for ax, what in zip(axes, ["column of views a", "row of views b"]):
        ax.set_xlabel(what)
        ax.set_ylabel(f"mean SSIM of the {what.split()[0]}")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    if len(sys.argv) >= 3 and sys.argv[1] == "geometry":
        geometry(sys.argv[2])
    elif len(sys.argv) >= 4 and sys.argv[1] == "hero":
        hero(sys.argv[2], sys.argv[3])
    elif len(sys.argv) >= 6 and sys.argv[1] == "methods":
        methods(sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5:])
    elif len(sys.argv) >= 6 and sys.argv[1] == "side-by-side":
        side_by_side(sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5:])
    elif len(sys.argv) >= 4 and sys.argv[1] == "robustness":
        robustness(sys.argv[2], sys.argv[3])
    elif len(sys.argv) >= 4 and sys.argv[1] == "scaling":
        scaling(sys.argv[2], sys.argv[3])
    elif len(sys.argv) >= 3 and sys.argv[1] == "scaling-table":
        scaling_table(sys.argv[2])
    elif len(sys.argv) >= 4 and sys.argv[1] == "frontier":
        frontier(sys.argv[2], sys.argv[3:])
    elif len(sys.argv) >= 4 and sys.argv[1] == "banding":
        banding(sys.argv[2], sys.argv[3:])
    else:
        sys.exit(__doc__)

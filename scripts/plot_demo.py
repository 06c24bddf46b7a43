#!/usr/bin/env python3
"""Plots of the demo's contact-model comparison, from the CSV files stance-compare writes.

Usage: plot_demo.py <directory with <trial>_*.csv> [trial ...]

For every trial: <trial>_reactions.png (simulated total reaction against the measured ground reaction
over stance, one panel per component, one line per contact model: Hamner et al. 2013 Fig. 4) and
<trial>_contributions.png (mean-free series of the ankle and knee moments' contributions, and the
muscles' where present, to fore-aft and vertical mass-centre acceleration over stance: Hamner et al. 2013 Fig. 5).
For all trials together: nrmse.png (Dorn et al. 2012 Fig. 6). With an angular momentum file:
<trial>_angular_momentum.png (arms and legs about the vertical axis through the mass centre:
Hamner et al. 2010, Hamner and Delp 2013, Fig. 6).
"""
import csv
import math
import os
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COMPONENTS = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]
UNITS = {"F": "BW", "M": "N·m/kg"}
TITLES = {"Fx": "fore-aft force", "Fy": "vertical force", "Fz": "mediolateral force",
          "Mx": "frontal moment", "My": "vertical moment", "Mz": "sagittal moment"}
# Colours by position in the order stance-compare writes the contact models (its --list-models order).
PALETTE = ["tab:blue", "tab:orange", "tab:red", "tab:olive", "tab:green", "tab:purple", "tab:brown", "tab:pink",
           "tab:cyan", "tab:gray"]


def model_styles(models, series_of):
    """(colour, line style) per model: a colour by its position, and a dotted line when its series equals
    an earlier model's (Ball gives Point's answer, FootWeld Weld's), so that both stay visible."""
    styles, earlier = {}, []
    for i, m in enumerate(models):
        series = series_of(m)
        same = any(len(series) == len(e) and all(math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-9) for a, b in zip(series, e))
                   for e in earlier)
        earlier.append(series)
        styles[m] = (PALETTE[i % len(PALETTE)], ":" if same else "-")
    return styles


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def body_scale(metrics_rows):
    row = metrics_rows[0]
    return float(row["body_weight_N"]), float(row["mass_kg"])


def stance_series(rows, model, contact, column):
    """(percent, value) of one model and contact, in time order, first loaded interval only."""
    picked = [r for r in rows if r["model"] == model and r["contact"] == contact]
    picked.sort(key=lambda r: float(r["time"]))
    out_p, out_v, last = [], [], -1.0
    for r in picked:
        p = float(r["percent"])
        if p < last:  # a second stance of the same foot: keep the first
            break
        last = p
        out_p.append(p)
        out_v.append(float(r[column]))
    return out_p, out_v


def main_contact(rows):
    """The contact with the most loaded frames in its first stance."""
    counts = defaultdict(int)
    model = rows[0]["model"]
    for c in {r["contact"] for r in rows}:
        counts[c] = len(stance_series(rows, model, c, "time")[0])
    return max(counts, key=counts.get)


def plot_reactions(directory, trial):
    rows = read_csv(os.path.join(directory, f"{trial}_reactions.csv"))
    weight, mass = body_scale(read_csv(os.path.join(directory, f"{trial}_metrics.csv")))
    contact = main_contact(rows)
    models = list(dict.fromkeys(r["model"] for r in rows))
    styles = model_styles(models, lambda m: [x for comp in COMPONENTS
                                             for x in stance_series(rows, m, contact, "simulated_" + comp)[1]])
    fig, axes = plt.subplots(2, 3, figsize=(14, 7.5), sharex=True)
    for ax, comp in zip(axes.flat, COMPONENTS):
        scale = weight if comp[0] == "F" else mass
        for m in models:
            p, v = stance_series(rows, m, contact, "simulated_" + comp)
            color, line = styles[m]
            ax.plot(p, [x / scale for x in v], color=color, linestyle=line, linewidth=1.4, label=m)
        p, v = stance_series(rows, models[0], contact, "measured_" + comp)
        ax.plot(p, [x / scale for x in v], color="0.35", linewidth=5, alpha=0.35, label="measured", zorder=0)
        ax.set_title(f"{TITLES[comp]} {comp}")
        ax.set_ylabel(f"{comp} ({UNITS[comp[0]]})")
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("stance (%)")
    axes[0, 0].legend(fontsize=8, ncol=2)
    fig.suptitle(f"{trial}: simulated total constraint reaction vs measured ground reaction about the CoP, "
                 f"stance of {contact} (Hamner et al. 2013 Fig. 4)")
    fig.tight_layout()
    path = os.path.join(directory, f"{trial}_reactions.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_contributions(directory, trial):
    rows = read_csv(os.path.join(directory, f"{trial}_contributions.csv"))
    contact = main_contact(rows)
    side = contact[-1]
    names = list(dict.fromkeys(r["contributor"] for r in rows))
    shown = [n for n in names if n.startswith("ankle_" + side) or "knee_" + side in n]
    shown += [n for n in ["soleus", "vasti", "gastrocnemius"] if n in names]
    models = list(dict.fromkeys(r["model"] for r in rows))
    styles = model_styles(models, lambda m: [x for name in shown for col in ("ax", "ay")
                                             for x in stance_series([r for r in rows if r["contributor"] == name],
                                                                    m, contact, col)[1]])
    fig, axes = plt.subplots(2, len(shown), figsize=(max(3.6 * len(shown), 9.0), 6.5), sharex=True, squeeze=False)
    for j, name in enumerate(shown):
        sub = [r for r in rows if r["contributor"] == name]
        for i, (col, label) in enumerate([("ax", "fore-aft"), ("ay", "vertical")]):
            ax = axes[i, j]
            for m in models:
                p, v = stance_series(sub, m, contact, col)
                color, line = styles[m]
                ax.plot(p, v, color=color, linestyle=line, linewidth=1.3, label=m)
            ax.axhline(0.0, color="0.6", linewidth=0.8)
            ax.set_title(f"{name}: {label}")
            ax.set_ylabel(f"{label} a_com (m/s²)")
            ax.grid(alpha=0.3)
            if i == 1:
                ax.set_xlabel("stance (%)")
    axes[0, 0].legend(fontsize=7, ncol=2)
    fig.suptitle(f"{trial}: contributions to the mass-centre acceleration,\nstance of {contact} (Hamner et al. 2013 Fig. 5)")
    fig.tight_layout()
    path = os.path.join(directory, f"{trial}_contributions.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_nrmse(directory, trials):
    fig, axes = plt.subplots(1, len(trials), figsize=(5.2 * len(trials), 4.5), squeeze=False)
    for ax, trial in zip(axes[0], trials):
        rows = [r for r in read_csv(os.path.join(directory, f"{trial}_metrics.csv")) if r["window"] == "stance"]
        models = [r["model"] for r in rows]
        width = 0.2
        for k, (comp, label) in enumerate([("Fy", "vertical"), ("Fx", "fore-aft"), ("Fz", "mediolateral"),
                                           ("total_force", "total")]):
            key = "nrmse_" + comp
            ax.bar([i + (k - 1.5) * width for i in range(len(models))], [float(r[key]) for r in rows], width,
                   label=label)
        ax.set_xticks(range(len(models)))
        ax.set_xticklabels(models, rotation=45, ha="right")
        ax.set_yscale("log")
        ax.set_ylabel("NRMSE (RMS difference / peak measured)")
        ax.set_title(trial)
        ax.grid(axis="y", alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("NRMSE of the simulated ground reaction force per contact model (Dorn et al. 2012 Fig. 6)")
    fig.tight_layout()
    path = os.path.join(directory, "nrmse.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_angular_momentum(directory, trial):
    path_csv = os.path.join(directory, f"{trial}_angular_momentum.csv")
    if not os.path.exists(path_csv):
        return None
    rows = read_csv(path_csv)
    t = [float(r["time"]) for r in rows]
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for key, style in [("arms_Hy", "--"), ("legs_Hy", "-")]:
        if key in rows[0]:
            ax.plot(t, [float(r[key]) for r in rows], style, color="black", label=key.replace("_Hy", ""))
    ax.axhline(0.0, color="0.7", linewidth=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("angular momentum about vertical axis (kg·m²/s)")
    ax.set_title(f"{trial}: arms and legs, vertical axis through the mass centre\n(Hamner et al. 2010 Fig. 6)", fontsize=10)
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path = os.path.join(directory, f"{trial}_angular_momentum.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv):
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    directory = argv[1]
    trials = argv[2:] or sorted(f[: -len("_metrics.csv")] for f in os.listdir(directory) if f.endswith("_metrics.csv"))
    if not trials:
        print(f"plot_demo.py: no <trial>_metrics.csv in {directory}", file=sys.stderr)
        return 1
    written = []
    for trial in trials:
        written += [plot_reactions(directory, trial), plot_contributions(directory, trial)]
        momentum = plot_angular_momentum(directory, trial)
        if momentum:
            written.append(momentum)
    written.append(plot_nrmse(directory, trials))
    for w in written:
        print("wrote", w)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

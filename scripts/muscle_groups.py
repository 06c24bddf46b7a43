#!/usr/bin/env python3
"""Muscle-group contributions to the mass-centre acceleration over stance, from stance-iaa's output
(Hamner et al. 2010 Fig. 5: propulsion and support of the body mass centre during running).

Usage: muscle_groups.py <name>_InducedAccelerations_center_of_mass.sto <side: l|r> <out.png> [out.csv]

Reads the contributor columns <c>_X, <c>_Y of the mass-centre storage (either --format), sums the
stance limb's muscles into the paper's groups (quadriceps, soleus, gastrocnemius, gluteus maximus,
gluteus medius, hamstrings, adductors, iliopsoas, tibialis anterior) and the arm actuators of both
arms, and plots fore-aft (X) and vertical (Y) over stance with "all muscles" (every muscle of the
model) against the mass-centre acceleration the measured ground reaction implies (the `measured`
column minus g). Writes the series as CSV (percent of stance, then <group>_X, <group>_Y) when asked.

Stance is the frames whose measured ground reaction is not zero (the `measured` column differs from
g). The findings the demo asserts (tests/tools/test_demo_findings.py) are computed by `findings` here.
"""
import csv
import sys

# Hamner et al. 2010 Fig. 5 groups, as the muscle names of the gait2392-family models (Hamner's).
GROUPS = {
    "quadriceps": ["rect_fem", "vas_med", "vas_int", "vas_lat"],
    "soleus": ["soleus"],
    "gastrocnemius": ["med_gas", "lat_gas"],
    "gluteus maximus": ["glut_max1", "glut_max2", "glut_max3"],
    "gluteus medius": ["glut_med1", "glut_med2", "glut_med3"],
    "hamstrings": ["semimem", "semiten", "bifemlh", "bifemsh"],
    "adductors": ["add_long", "add_brev", "add_mag1", "add_mag2", "add_mag3"],
    "iliopsoas": ["iliacus", "psoas"],
    "tibialis anterior": ["tib_ant"],
}
ARMS = ["arm_flex", "arm_add", "arm_rot", "elbow_flex", "pro_sup"]
STANDARD_GRAVITY = 9.80665  # m/s², the bundled models' <gravity>
NOT_MUSCLES = {"total", "measured", "gravity", "velocity", "FX", "FY", "FZ", "MX", "MY", "MZ"}


def read_storage(path):
    """(labels, rows) of an OpenSim storage: labels after 'time', rows as lists of floats."""
    with open(path) as f:
        lines = f.read().splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().lower() == "endheader") + 1
    labels = lines[start].split("\t")
    rows = [[float(x) for x in line.split("\t")] for line in lines[start + 1:] if line.strip()]
    return labels, rows


def contributors(labels):
    """Contributor names in file order, from the <c>_X columns."""
    return [label[:-2] for label in labels[1:] if label.endswith("_X")]


def stance_interval(labels, rows):
    """(t0, t1): the first and last frame with a measured ground reaction, |measured − g| > 0.1 m/s²
    (1 % of g; a measured load of 1 % of body weight), from the `measured` columns."""
    index = {label: i for i, label in enumerate(labels)}
    if "measured_Y" not in index:
        raise SystemExit("the mass-centre file has no measured column: stance cannot be found")
    loaded = [r[0] for r in rows
              if abs(r[index["measured_X"]]) + abs(r[index["measured_Y"]] + STANDARD_GRAVITY) + abs(r[index["measured_Z"]]) > 0.1]
    if len(loaded) < 2:
        raise SystemExit("fewer than two frames with a measured ground reaction")
    return loaded[0], loaded[-1]


def series(path, side):
    """{'percent': [...], name: ([X...], [Y...])} over stance (`stance_interval`): the groups, 'arms',
    'all muscles', 'total' and 'measured' (the measured ground reaction's share, measured − g)."""
    labels, rows = read_storage(path)
    index = {label: i for i, label in enumerate(labels)}
    names = contributors(labels)
    t0, t1 = stance_interval(labels, rows)
    picked = [r for r in rows if t0 - 1e-9 <= r[0] <= t1 + 1e-9]
    out = {"percent": [100.0 * (r[0] - t0) / (t1 - t0) for r in picked], "interval": (t0, t1)}

    def summed(columns):
        xs, ys = [], []
        for r in picked:
            xs.append(sum(r[index[c + "_X"]] for c in columns))
            ys.append(sum(r[index[c + "_Y"]] for c in columns))
        return xs, ys

    for group, muscles in GROUPS.items():
        columns = [f"{m}_{side}" for m in muscles if f"{m}_{side}_X" in index]
        if len(columns) != len(muscles):
            raise SystemExit(f"{path}: group {group}: muscles {muscles} of side {side} not all in the file")
        out[group] = summed(columns)
    out["arms"] = summed([f"{a}_{s}" for a in ARMS for s in "rl" if f"{a}_{s}_X" in index])
    reserves = {n for n in names if n.endswith("_reserve")} | {n for n in names for a in ARMS if n.startswith(a + "_")}
    muscles = [n for n in names if n not in NOT_MUSCLES and n not in reserves and n != "rigid_tendon_velocity"]
    out["all muscles"] = summed(muscles)
    out["total"] = summed(["total"])
    if "measured_X" in index:
        # measured = F_measured/m + g: the ground reaction's own share is measured − g (the models'
        # gravity, standard g along −Y), what the paper's Fig. 5 draws in gray.
        x, y = summed(["measured"])
        out["measured"] = (x, [v + STANDARD_GRAVITY for v in y])
    return out


def findings(s):
    """Hamner et al. 2010's statements on the series `s` (stance split at 50 %):
    braking: the group with the most negative fore-aft peak in early stance; support_early: the
    group with the largest vertical peak in early stance; propulsion and support_late: the two groups
    with the largest forward and vertical peaks in late stance; arms_fraction: the arms' largest
    |acceleration| over the peak |total| (max of the fore-aft and vertical ratios)."""
    early = [i for i, p in enumerate(s["percent"]) if p <= 50.0]
    late = [i for i, p in enumerate(s["percent"]) if p > 50.0]
    groups = list(GROUPS)

    def peak(name, axis, frames, sign):
        return max(sign * s[name][axis][i] for i in frames)

    f = {
        "braking": max(groups, key=lambda g: peak(g, 0, early, -1.0)),
        "support_early": max(groups, key=lambda g: peak(g, 1, early, 1.0)),
        "propulsion": sorted(groups, key=lambda g: -peak(g, 0, late, 1.0))[:2],
        "support_late": sorted(groups, key=lambda g: -peak(g, 1, late, 1.0))[:2],
    }
    every = range(len(s["percent"]))
    ratios = []
    for axis in (0, 1):
        total_peak = max(abs(s["total"][axis][i]) for i in every)
        ratios.append(max(abs(s["arms"][axis][i]) for i in every) / total_peak)
    f["arms_fraction"] = max(ratios)
    if "measured" in s:
        n = len(s["percent"])
        f["all_muscles_vs_measured_rms"] = [
            (sum((s["all muscles"][axis][i] - s["measured"][axis][i]) ** 2 for i in range(n)) / n) ** 0.5 for axis in (0, 1)]
    return f


def plot(s, png, title):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(GROUPS) + ["arms"]
    fig, axes = plt.subplots(2, 1, figsize=(9, 8), sharex=True)
    for axis, (ax, label) in enumerate(zip(axes, ["fore-aft (X)", "vertical (Y)"])):
        for name in names:
            ax.plot(s["percent"], s[name][axis], label=name)
        ax.plot(s["percent"], s["all muscles"][axis], color="black", linewidth=2, label="all muscles")
        if "measured" in s:
            ax.plot(s["percent"], s["measured"][axis], color="gray", linewidth=4, alpha=0.5, label="measured GRF / m")
        ax.axhline(0.0, color="black", linewidth=0.5)
        ax.set_ylabel(f"{label} m/s²")
    axes[0].set_title(title)
    axes[1].set_xlabel("% of stance")
    axes[0].legend(fontsize=7, ncol=3)
    fig.tight_layout()
    fig.savefig(png, dpi=110)


def write_csv(s, path):
    names = [n for n in s if n not in ("percent", "interval")]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["percent_of_stance"] + [f"{n}_{a}".replace(" ", "_") for n in names for a in "XY"])
        for i, p in enumerate(s["percent"]):
            w.writerow([f"{p:.6g}"] + [repr(s[n][a][i]) for n in names for a in (0, 1)])


def main(argv):
    if len(argv) not in (4, 5):
        print(__doc__)
        return 2
    path, side, png = argv[1], argv[2], argv[3]
    s = series(path, side)
    t0, t1 = s["interval"]
    print(f"stance of side {side}: {t0:g} to {t1:g} s, {len(s['percent'])} frames")
    f = findings(s)
    plot(s, png, f"muscle contributions over the stance of side {side}, {t0:g}–{t1:g} s (Hamner et al. 2010 Fig. 5)")
    if len(argv) == 5:
        write_csv(s, argv[4])
    print(f"largest braking in early stance: {f['braking']}; largest support in early stance: {f['support_early']}")
    print(f"largest propulsion in late stance: {', '.join(f['propulsion'])}; largest support in late stance: "
          f"{', '.join(f['support_late'])}")
    print(f"arms: at most {100 * f['arms_fraction']:.2f} % of the peak mass-centre acceleration")
    if "all_muscles_vs_measured_rms" in f:
        x, y = f["all_muscles_vs_measured_rms"]
        print(f"all muscles vs the measured GRF's mass-centre acceleration: RMS {x:.2f} m/s² fore-aft, {y:.2f} m/s² vertical")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

#!/usr/bin/env python3
"""The induced acceleration analysis of the bundled running trial (Hamner, Seth & Delp 2010, subject 02)
from Python: rolling contacts, the model's reserve and residual actuators with CMC's controls. Prints
the largest contributors to the vertical mass-centre acceleration in stance and plots them against the
total and the acceleration the measured ground reactions imply, (sum of F)/m + g.

    PYTHONPATH=build/python python3 examples/python/iaa_running.py [out.png]

The model's muscles are not contributors yet (stance does not model muscle forces), so 'total' lacks
them and stays far from the measured curve (the analysis's checks say so); docs/python.md.
"""
import pathlib
import sys

import numpy as np

import stance

DATA = pathlib.Path(__file__).resolve().parents[2] / "data" / "running_hamner2010_subject02_iaa"


def main():
    a = stance.induced_accelerations(str(DATA / "subject02_running_RRA_cycle02_sim02_07_v232.osim"),
                                     states=str(DATA / "subject02_running_CMC_states_at_IAA_times.sto"),
                                     loads=str(DATA / "subject02_grf_HiFreq.xml"),
                                     actuators=[str(DATA / "gait2392_CMC_Actuators_232.xml")],
                                     controls=str(DATA / "subject02_running_CMC_controls.xml"),
                                     contact="rolling", threshold=15.0)
    vertical = a.com[:, :, 1]  # (frames, contributors), m/s^2
    measured = sum(m[:, :3] for m in a.measured.values()) / a.model.total_mass + a.model.gravity  # (frames, 3)
    stance_frames = a.loaded.any(axis=1)
    others = [j for j, c in enumerate(a.contributors) if c != "total"]
    largest = sorted(others, key=lambda j: -np.abs(vertical[stance_frames, j]).mean())[:4]
    print(f"{len(a.times)} frames, {a.loaded.sum()} loaded contact-frames; mean vertical acceleration in stance (m/s^2):")
    for j in [0] + largest:
        print(f"  {a.contributors[j]:>12s} {vertical[stance_frames, j].mean():8.3f}")
    print(f"  {'measured':>12s} {measured[stance_frames, 1].mean():8.3f}")
    for c in a.checks:
        if not c.passed:
            print("check failed:", c.name, f"{c.value:.3g} {c.unit} > {c.tolerance:.3g}")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot")
        return
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(a.times, vertical[:, 0], "k", lw=2, label="total")
    ax.plot(a.times, measured[:, 1], "k--", lw=2, label="measured: ΣF/m + g")
    for j in largest:
        ax.plot(a.times, vertical[:, j], label=a.contributors[j])
    ax.set_xlabel("time (s)")
    ax.set_ylabel("vertical mass-centre acceleration (m/s²)")
    ax.legend(fontsize=8)
    out = sys.argv[1] if len(sys.argv) > 1 else "iaa_running.png"
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print("wrote", out)


if __name__ == "__main__":
    main()

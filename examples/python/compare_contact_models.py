#!/usr/bin/env python3
"""The contact models compared on the bundled running trial (Hamner, Seth & Delp 2010, subject 02) from
Python, as scripts/demo runs `stance-compare`: inverse dynamics of the IK coordinates (15 Hz low-pass)
under the measured ground reactions gives the joint moments; every contact model then replaces the
measured reaction by its own. Prints the NRMSE table (RMS difference between simulated and measured
force / peak measured, per component and their vector sum; Dorn et al. 2012 Fig. 6) and plots the
measured and each model's simulated vertical ground reaction of both feet.

    PYTHONPATH=build/python python3 examples/python/compare_contact_models.py [out.png]

docs/python.md#comparing-contact-models.
"""
import pathlib
import sys

import numpy as np

import stance

DATA = pathlib.Path(__file__).resolve().parents[2] / "data" / "running_hamner2010_subject02_iaa"


def main():
    c = stance.compare_contact_models(str(DATA / "subject02_running_RRA_cycle02_sim02_07_v232.osim"),
                                      coordinates=str(DATA / "subject02_running_arms_ik.mot"), lowpass=15.0,
                                      loads=str(DATA / "subject02_grf_HiFreq.xml"), t0=0.72, t1=1.42)
    print(f"{len(c.models)} contact models, {len(c.analyses[c.models[0]].times)} frames; "
          "nrmse (RMS difference / peak |measured|):")
    print(f"{'model':<12s}" + "".join(f"{h:>9s}" for h in ("Fx", "Fy", "Fz", "total")))
    for model, row in zip(c.models, c.nrmse):
        print(f"{model:<12s}" + "".join(f"{v:9.3f}" for v in row))
    best = c.models[int(np.argmin(c.nrmse[:, 3]))]
    print(f"lowest total nrmse: {best}; every check passed: {c.passed}")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot")
        return
    fig, axes = plt.subplots(1, len(c.contacts), figsize=(11, 4), sharey=True)
    weight = c.body_weight
    for ax, contact in zip(np.atleast_1d(axes), c.contacts):
        first = c.analyses[c.models[0]]
        ax.plot(first.times, first.measured[contact][:, 1] / weight, "k", lw=2.5, label="measured")
        for model in c.models:
            a = c.analyses[model]
            simulated = np.where(a.loaded[:, a.contacts.index(contact)], a.reactions[contact][:, 0, 1], np.nan)
            ax.plot(a.times, simulated / weight, lw=1, label=model)  # 'total' contributor, loaded frames only
        ax.set_title(f"vertical GRF, {contact}")
        ax.set_xlabel("time (s)")
    np.atleast_1d(axes)[0].set_ylabel("vertical ground reaction (body weights)")
    np.atleast_1d(axes)[-1].legend(fontsize=7)
    out = sys.argv[1] if len(sys.argv) > 1 else "compare_contact_models.png"
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print("wrote", out)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""The papers' qualitative findings, checked on what stance-compare prints for the demo's trials.

Usage: test_demo_findings.py <stance-compare> <data directory> <scratch directory> <plot script> [<stance-iaa>]

The expectations are the papers' statements (Hamner et al. 2013 Sec. 3, Hamner et al. 2010 Fig. 6), not numbers of our own
output: Rolling and Point reproduce the measured forces far better than Weld; Point produces no
moment; Weld produces moments far larger than measured around toe-off; Rolling produces a vertical
moment and nothing about X or Z at the CoP; MultiPoint's superposition error is close to Ball's
(Dorn et al. 2012); with the weld, soleus supports less and vasti more than
with the rolling constraint; the arms' angular momentum about the vertical axis counterbalances the
legs'. With stance-iaa: the muscle findings of Hamner et al. (2010) on OpenSim's running IAA setup,
every muscle computed from the CMC states (scripts/muscle_groups.py): the quadriceps are the largest
contributors to braking and support in early stance, soleus and gastrocnemius the largest to
propulsion and support in late stance, the arms below 1 % of the peak mass-centre acceleration. And
the invariants: superposition to machine precision for every model, the two-way mass-centre
check for the hard-constraint models, identical output for 1 and 2 threads and for a second run.
"""
import csv
import math
import os
import shutil
import subprocess
import sys
import tempfile

failures = []


def check(condition, message):
    if not condition:
        failures.append(message)
        print("FAIL:", message)


def run(tool, args):
    done = subprocess.run([tool] + args, capture_output=True, text=True)
    if done.returncode != 0:
        print(done.stdout, done.stderr)
        raise SystemExit(f"stance-compare {' '.join(args)} failed with exit code {done.returncode}")
    return done.stdout


def tables(text):
    """'## key: ...' blocks: {key: {row label: [numbers]}, key + '.header': [column names]}."""
    out, key = {}, None
    lines = text.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("## "):
            key = line[3:].split(":")[0]
            out[key] = {}
            out[key + ".header"] = lines[i + 1].split()[1:]
            continue
        if key and line.strip() and not line.startswith(("model", "wrote", "warning", "time:", "==")):
            parts = line.split()
            try:
                out[key][parts[0]] = [float(x) for x in parts[1:]]
            except ValueError:
                key = None
        elif not line.strip():
            key = None
    return out


def column(t, key, name):
    return t[key + ".header"].index(name)


def norm(v):
    return math.sqrt(sum(x * x for x in v))


def metrics(path):
    with open(path, newline="") as f:
        return {(r["model"], r["window"]): r for r in csv.DictReader(f)}


def without_timing(text):
    """stdout without what depends on the clock or the thread count (it states them): the "time:" and
    "wrote" lines, and the seconds column of the invariants table, found by its header label (other
    tables' rows of as many fields, such as nrmse's, keep every column)."""
    keep, seconds = [], None
    for line in text.splitlines():
        if line.startswith("time:") or line.startswith("wrote "):
            continue
        parts = line.split()
        if line.startswith("## "):
            seconds = None
        elif parts and parts[0] == "model" and "seconds" in parts:
            seconds = parts.index("seconds")
        elif seconds is not None and len(parts) > seconds:
            line = " ".join(parts[:seconds] + parts[seconds + 1:])
        keep.append(line)
    return "\n".join(keep)


def fresh_directory(path):
    """An empty directory at path: files of an earlier run must not stand in for this run's."""
    shutil.rmtree(path, ignore_errors=True)
    os.makedirs(path)


# The contact models and how each is solved, from the tool's own registry (stance-compare --list-models).
MODELS, HARD = [], []
NOT_FAR_BETTER = {"running_rajagopal2016"}


def read_models(tool):
    """Fills MODELS (every contact model) and HARD (those solved as hard constraints) from the tool."""
    done = subprocess.run([tool, "--list-models"], capture_output=True, text=True, check=True)
    for line in done.stdout.splitlines():
        name, solve, _ = line.split("\t", 2)
        MODELS.append(name)
        if solve == "hard":
            HARD.append(name)
    check(len(MODELS) >= 9 and "rolling" in HARD and "singlepoint" in MODELS and "singlepoint" not in HARD,
          f"stance-compare --list-models lists the papers' models: {MODELS}")


SELF_TEST_OUTPUT = """model rolling
## nrmse: RMS difference / peak |measured| per force component, and their vector sum (Dorn et al. 2012 Fig. 6)
model            Fx         Fy         Fz      total
rolling       0.100      0.200      0.300      0.400

## invariants: max over frames and contributors
model       superposition_com(m/s^2)  superposition_reaction(N)  two_way_com(m/s^2)  seconds
rolling                   1.00e-15                   2.00e-13            3.00e-15    1.234
point                          nan                   2.00e-13            3.00e-15    1.234
time: 2.5 s
"""


def self_test():
    """The parsers above on made-up output that they must tell apart, and must not: a comparison
    that cannot fail is caught here. Returns the number of failures."""
    before = len(failures)
    base = without_timing(SELF_TEST_OUTPUT)
    check(without_timing(SELF_TEST_OUTPUT.replace("1.234", "9.876").replace("2.5 s", "7 s")) == base,
          "self-test: the seconds and the time line are not left out of the comparison")
    check(without_timing(SELF_TEST_OUTPUT.replace("0.400", "0.401")) != base,
          "self-test: the nrmse table's total column is left out of the comparison")
    check(without_timing(SELF_TEST_OUTPUT.replace("2.00e-13", "2.00e-12", 1)) != base,
          "self-test: the invariants' values are left out of the comparison")
    t = tables(SELF_TEST_OUTPUT)
    check(t["nrmse"]["rolling"] == [0.1, 0.2, 0.3, 0.4], f"self-test: the nrmse row reads {t['nrmse'].get('rolling')}")
    check(t["invariants"]["rolling"][:3] == [1e-15, 2e-13, 3e-15], "self-test: the invariants row is misread")
    sup_com = t["invariants"]["point"][0]
    check(not sup_com < 1e-10, "self-test: a nan superposition residual passes the invariant's check")
    with tempfile.TemporaryDirectory() as scratch:
        stale = os.path.join(scratch, "out", "stale.png")
        os.makedirs(os.path.dirname(stale))
        with open(stale, "w") as f:
            f.write("x" * 20000)
        fresh_directory(os.path.dirname(stale))
        check(not os.path.exists(stale), "self-test: a file of an earlier run survives fresh_directory")
    return len(failures) - before


def hamner_muscles(stance_iaa, hamner, scratch, scripts):
    """Hamner et al. (2010) Fig. 5's findings on the 36 CMC frames of OpenSim's running IAA setup, with
    every muscle's force from its CMC states (the left foot's stance)."""
    out_dir = os.path.join(scratch, "running_opensim")
    done = subprocess.run([stance_iaa, "--setup", f"{hamner}/subject02_Setup_IAA_02_232.xml", "--states",
                           f"{hamner}/subject02_running_CMC_states_at_IAA_times.sto", "--step-interval", "1",
                           "--out", out_dir, "--strict"], capture_output=True, text=True)
    check(done.returncode == 0, f"stance-iaa on the running setup failed: {done.stdout[-2000:]} {done.stderr}")
    if done.returncode != 0:
        return
    check("92 muscle contributors computed natively" in done.stdout, "stance-iaa did not compute the 92 muscles")
    sys.path.insert(0, scripts)
    import muscle_groups  # noqa: E402 (scripts/, found from the plot script's folder)

    s = muscle_groups.series(os.path.join(out_dir, "subject02_running_arms_InducedAccelerations_center_of_mass.sto"), "l")
    f = muscle_groups.findings(s)
    print(f"hamner 2010 muscles: {f}")
    check(f["braking"] == "quadriceps", f"hamner muscles: the largest braking in early stance is {f['braking']}, not the quadriceps")
    check(f["support_early"] == "quadriceps",
          f"hamner muscles: the largest support in early stance is {f['support_early']}, not the quadriceps")
    check(set(f["propulsion"]) == {"soleus", "gastrocnemius"},
          f"hamner muscles: the largest propulsion in late stance is {f['propulsion']}, not soleus and gastrocnemius")
    check(set(f["support_late"]) == {"soleus", "gastrocnemius"},
          f"hamner muscles: the largest support in late stance is {f['support_late']}, not soleus and gastrocnemius")
    check(f["arms_fraction"] < 0.01, f"hamner muscles: the arms reach {100 * f['arms_fraction']:.2f} % of the peak acceleration")
    # The paper's supplemental check: all muscles against the measured ground reaction's share. Its
    # vertical part matches within 1.5 m/s² RMS (of a 23 m/s² peak); fore-aft, the rolling feet of this
    # setup put 2.2 m/s² RMS between them (reported in docs/muscles.md), so the bound is looser there.
    x, y = f["all_muscles_vs_measured_rms"]
    check(y < 1.5 and x < 3.0, f"hamner muscles: all muscles vs measured RMS {x:.2f} fore-aft, {y:.2f} vertical m/s²")
    png = os.path.join(out_dir, "running_hamner2010_muscle_groups.png")
    muscle_groups.plot(s, png, "muscle groups")
    check(os.path.exists(png) and os.path.getsize(png) > 10000, "running_hamner2010_muscle_groups.png was not drawn")


def main(argv):
    if argv[1:] == ["--self-test"]:
        n = self_test()
        print("all self-tests of the output parsers passed" if n == 0 else f"{n} self-test(s) failed")
        return 1 if n else 0
    tool, data, scratch, plot = argv[1:5]
    fresh_directory(scratch)
    if self_test():
        return 1
    read_models(tool)
    hamner = os.path.join(data, "running_hamner2010_subject02_iaa")
    rajagopal = os.path.join(data, "running_rajagopal2016_subject01")
    walking = os.path.join(data, "walking_gait2392_subject01")
    trials = {
        "running_hamner2010": [
            "--model", f"{hamner}/subject02_running_RRA_cycle02_sim02_07_v232.osim",
            "--loads", f"{hamner}/subject02_grf_HiFreq.xml", "--coordinates", f"{hamner}/subject02_running_arms_ik.mot",
            "--lowpass", "15", "--t0", "0.72", "--t1", "1.42",
            "--momentum-group", "arms=humerus_r,ulna_r,radius_r,hand_r,humerus_l,ulna_l,radius_l,hand_l",
            "--momentum-group", "legs=femur_r,tibia_r,talus_r,calcn_r,toes_r,femur_l,tibia_l,talus_l,calcn_l,toes_l"],
        "running_rajagopal2016": [
            "--model", f"{rajagopal}/subject01_RRA_Adjusted.osim", "--loads", f"{rajagopal}/externalLoads_run.xml",
            "--q", f"{rajagopal}/cmc_Kinematics_q.sto", "--u", f"{rajagopal}/cmc_Kinematics_u.sto",
            "--udot", f"{rajagopal}/cmc_Kinematics_dudt.sto", "--muscle-forces", f"{rajagopal}/cmc_Actuation_force.sto",
            "--group", "soleus=soleus_r", "--group", "vasti=vasint_r,vaslat_r,vasmed_r",
            "--group", "gastrocnemius=gasmed_r,gaslat_r"],
        "walking_gait2392": [
            "--model", f"{walking}/subject01_simbody_adjusted.osim", "--loads", f"{walking}/subject01_walk1_grf.xml",
            "--q", f"{walking}/subject01_walk1_Kinematics_q.sto", "--u", f"{walking}/subject01_walk1_Kinematics_u.sto",
            "--udot", f"{walking}/subject01_walk1_Kinematics_dudt.sto", "--in-degrees", "yes", "--step-interval", "5"],
    }
    for name, args in trials.items():
        out_dir = os.path.join(scratch, "threads2")
        text = run(tool, ["--name", name, "--threads", "2", "--out", out_dir] + args)
        t = tables(text)
        m = metrics(os.path.join(out_dir, f"{name}_metrics.csv"))
        weight, mass = float(m[("rolling", "stance")]["body_weight_N"]), float(m[("rolling", "stance")]["mass_kg"])
        check(set(t["rms_difference"]) == set(MODELS), f"{name}: the RMS table has a row per contact model")

        # Rolling and Point reproduce the measured forces far better than Weld (Hamner et al. 2013 Table 2).
        # On the Rajagopal trial the finding does not hold as strongly: every model misses the impact
        # peak of F_y in early stance by the same amount (the CMC kinematics lack the impact), which
        # dominates the force error; reported here and in docs/contact-models.md, not asserted.
        weld_force = norm(t["rms_difference"]["weld"][:3])
        for model in ["rolling", "point"]:
            force = norm(t["rms_difference"][model][:3])
            if name in NOT_FAR_BETTER:
                print(f"reported: {name}: {model}'s force RMS difference {force:.3f} BW vs weld's {weld_force:.3f} BW "
                      f"(ratio {force / weld_force:.2f})")
                check(force < weld_force, f"{name}: {model}'s force RMS difference {force:.3f} BW is not below weld's")
            else:
                check(force < 0.5 * weld_force,
                      f"{name}: {model}'s force RMS difference {force:.3f} BW is not far below weld's {weld_force:.3f} BW")

        # MultiPoint's superposition error is close to Ball's (Dorn et al. 2012, Discussion and Fig. 6): the
        # total NRMSE over stance, and its mediolateral part, where the earlier layout failed by 5-10x
        # (docs/contact-models.md#why-multipoint-failed), at most 1.5x Ball's on every trial.
        for comp in ["nrmse_total_force", "nrmse_Fz"]:
            ball_e, multi_e = float(m[("ball", "stance")][comp]), float(m[("multipoint", "stance")][comp])
            print(f"reported: {name}: {comp} multipoint {multi_e:.3f}, ball {ball_e:.3f} (ratio {multi_e / ball_e:.2f})")
            check(multi_e <= 1.5 * ball_e,
                  f"{name}: multipoint's {comp} {multi_e:.3f} is not within 1.5x ball's {ball_e:.3f} (Dorn et al. 2012)")

        # Point produces no moment; Rolling only a vertical one (Hamner et al. 2013 Fig. 2, 4). From the
        # CSV's 17 digits.
        for comp in ["Mx", "My", "Mz"]:
            check(float(m[("point", "stance")][f"rms_simulated_{comp}"]) < 1e-9,
                  f"{name}: point produces a moment {comp}")
        for comp in ["Mx", "Mz"]:
            check(float(m[("rolling", "stance")][f"rms_simulated_{comp}"]) < 1e-9,
                  f"{name}: rolling produces a moment {comp} at the CoP")
        rolling_my = float(m[("rolling", "stance")]["rms_simulated_My"])
        measured_my = float(m[("rolling", "stance")]["rms_measured_My"])
        check(rolling_my > 0.25 * measured_my,
              f"{name}: rolling's vertical moment RMS {rolling_my:.3g} N·m is not of the order of the measured {measured_my:.3g}")

        # Weld produces moments far larger than measured around toe-off (Hamner et al. 2013 Sec. 3).
        weld_late = norm(t["late_stance"]["weld"][3:])
        measured_late = norm(t["late_stance"]["measured"][3:])
        check(weld_late > 5 * measured_late,
              f"{name}: weld's late-stance moment error {weld_late:.3f} N·m/kg is not far above the measured {measured_late:.3f}")

        # Invariants: superposition for every model, two-way for the hard models.
        for model in MODELS:
            sup_com, sup_reaction, two_way, _ = t["invariants"][model]
            check(sup_com < 1e-10, f"{name}: {model} superposition of the mass-centre acceleration {sup_com:g} m/s^2")
            check(sup_reaction < 1e-10 * weight,
                  f"{name}: {model} superposition of the reactions {sup_reaction:g} N")
            if model in HARD:
                check(two_way < 1e-10, f"{name}: {model} two-way mass-centre residual {two_way:g} m/s^2")

        # Identical output for one thread, and again for a second run.
        one = run(tool, ["--name", name, "--threads", "1", "--out", os.path.join(scratch, "threads1")] + args)
        check(without_timing(one) == without_timing(text), f"{name}: 1 and 2 threads print different tables")
        for suffix in ["_reactions.csv", "_contributions.csv", "_metrics.csv"]:
            with open(os.path.join(out_dir, name + suffix)) as a, open(os.path.join(scratch, "threads1", name + suffix)) as b:
                check(a.read() == b.read(), f"{name}{suffix}: 1 and 2 threads differ")
        again = run(tool, ["--name", name, "--threads", "2"] + args)
        check(without_timing(again) == without_timing(text), f"{name}: a second run prints different tables")

        if name == "running_rajagopal2016":
            # With the weld, soleus supports less and vasti more than with rolling (Hamner et al. 2013 Fig. 5).
            c = "contributions_calcn_r"
            soleus_y, vasti_y = column(t, c, "soleus.Y"), column(t, c, "vasti.Y")
            roll, weld = t[c]["rolling"], t[c]["weld"]
            check(weld[soleus_y] < roll[soleus_y] - 1.0,
                  f"rajagopal: soleus support with weld {weld[soleus_y]:.2f} is not below rolling's {roll[soleus_y]:.2f}")
            check(weld[vasti_y] > roll[vasti_y] + 1.0,
                  f"rajagopal: vasti support with weld {weld[vasti_y]:.2f} is not above rolling's {roll[vasti_y]:.2f}")
        if name == "running_hamner2010":
            # The arms counterbalance the legs about the vertical axis (Hamner et al. 2010 Fig. 6).
            with open(os.path.join(out_dir, f"{name}_angular_momentum.csv"), newline="") as f:
                rows = list(csv.DictReader(f))
            arms = [float(r["arms_Hy"]) for r in rows]
            legs = [float(r["legs_Hy"]) for r in rows]
            ma, ml = sum(arms) / len(arms), sum(legs) / len(legs)
            cov = sum((a - ma) * (b - ml) for a, b in zip(arms, legs))
            corr = cov / math.sqrt(sum((a - ma) ** 2 for a in arms) * sum((b - ml) ** 2 for b in legs))
            check(corr < -0.8, f"hamner: arms' and legs' vertical angular momenta correlate {corr:.2f}, not opposite")

    if len(argv) > 5:
        hamner_muscles(argv[5], hamner, scratch, os.path.dirname(os.path.abspath(plot)))

    # The plots are made from the CSV files.
    done = subprocess.run([sys.executable, plot, os.path.join(scratch, "threads2")], capture_output=True, text=True)
    check(done.returncode == 0, f"plot_demo.py failed: {done.stderr}")
    for png in ["running_hamner2010_reactions.png", "running_rajagopal2016_contributions.png",
                "running_hamner2010_angular_momentum.png", "nrmse.png"]:
        path = os.path.join(scratch, "threads2", png)
        check(os.path.exists(path) and os.path.getsize(path) > 10000, f"{png} was not drawn")

    if failures:
        print(f"{len(failures)} finding(s) or invariant(s) failed")
        return 1
    print("all the papers' findings and the invariants hold on the demo's trials")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

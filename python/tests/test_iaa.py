"""stance.induced_accelerations against the stance-iaa command on the same files: the command's
storage files (read by conftest.read_sto, not by the module) hold the reference numbers. In stance's
format the command prints the shortest decimal that reads back exactly, so "to the last printed digit"
is exact equality; in OpenSim's format (8 decimals) the printed rows are compared as text."""
import subprocess

import numpy as np
import pytest

import stance
from conftest import RUNNING, data_lines, read_sto

PENDULUM = dict(model=RUNNING / "double_pendulum.osim", states=RUNNING / "double_pendulum_states.sto",
                controls=RUNNING / "pendulum_controls.xml")
GAIT = dict(model=RUNNING / "subject02_running_RRA_cycle02_sim02_07_v232.osim",
            states=RUNNING / "subject02_running_CMC_states_at_IAA_times.sto", loads=RUNNING / "subject02_grf_HiFreq.xml",
            actuators=RUNNING / "gait2392_CMC_Actuators_232.xml", controls=RUNNING / "subject02_running_CMC_controls.xml")


def command(stance_iaa, out, files, *flags):
    args = [stance_iaa, "--model", str(files["model"]), "--states", str(files["states"]), "--controls", str(files["controls"]),
            "--out", str(out), "--name", "cmd", "--report-coordinates", "all", "--in-degrees", "no"]
    if "loads" in files:
        args += ["--loads", str(files["loads"]), "--actuators", str(files["actuators"])]
    subprocess.run(args + list(flags), check=True, capture_output=True, text=True)


def analysis(files, **options):
    extra = {}
    if "loads" in files:
        extra = dict(loads=str(files["loads"]), actuators=[str(files["actuators"])])
    return stance.induced_accelerations(str(files["model"]), states=str(files["states"]), controls=str(files["controls"]),
                                        **extra, **options)


def columns(labels, values, names):
    return np.column_stack([values[:, labels.index(n)] for n in names])


def check_against_command(a, out):
    labels, t, v = read_sto(out / "cmd_InducedAccelerations_center_of_mass.sto")
    assert np.array_equal(a.times, t)
    for j, c in enumerate(a.contributors):
        assert np.array_equal(a.com[:, j, :], columns(labels, v, [f"{c}_X", f"{c}_Y", f"{c}_Z"])), c
    for i, q in enumerate(a.coordinates):
        labels, t, v = read_sto(out / f"cmd_InducedAccelerations_{q}.sto")
        assert labels == a.contributors
        assert np.array_equal(a.qdd[:, :, i], v), q


def test_double_pendulum_equals_the_command(stance_iaa, tmp_path):
    command(stance_iaa, tmp_path, PENDULUM, "--format", "stance", "--bodies", "rod2")
    a = analysis(PENDULUM, bodies=["rod2"])
    assert a.contributors == ["total", "Torq1", "Torq2", "gravity", "velocity"]
    f, k, n = len(a.times), len(a.contributors), len(a.coordinates)
    assert f == 46  # every row of the states table
    assert a.com.shape == (f, k, 3) and a.qdd.shape == (f, k, n) and a.com.dtype == np.float64
    assert a.reactions == {} and a.loaded.shape == (f, 0)
    assert a.passed and [c.name for c in a.checks][:2] == ["superposition_qdd", "superposition_com"]
    check_against_command(a, tmp_path)
    labels, t, v = read_sto(tmp_path / "cmd_InducedAccelerations_rod2.sto")
    assert a.bodies["rod2"].shape == (f, k, 6)
    for j, c in enumerate(a.contributors):
        names = [f"{c}_{x}" for x in ("X", "Y", "Z", "Ox", "Oy", "Oz")]
        assert np.array_equal(a.bodies["rod2"][:, j, :], columns(labels, v, names)), c
    # File names may be os.PathLike, as pathlib.Path.
    by_path = stance.induced_accelerations(PENDULUM["model"], states=PENDULUM["states"], controls=PENDULUM["controls"])
    assert np.array_equal(by_path.com, a.com)
    assert by_path.write_opensim(tmp_path / "by_path")[0].startswith(str(tmp_path / "by_path"))
    # The attributes return the arrays assembled once, not copies.
    assert a.com is a.com and np.shares_memory(a.qdd, a.qdd)


def test_python_files_equal_the_command_files(stance_iaa, tmp_path):
    a = analysis(PENDULUM)
    for fmt in ("stance", "opensim"):
        out = tmp_path / fmt
        command(stance_iaa, out, PENDULUM, "--format", fmt)
        written = a.write_opensim(str(out / "py"), name="cmd", format=fmt, in_degrees=False)
        assert len(written) == 1 + len(a.coordinates)  # the mass centre and one file per coordinate
        for path in written:
            name = path.rsplit("/", 1)[-1]
            assert data_lines(path) == data_lines(out / name), (fmt, name)


def test_running_trial_with_contacts_equals_the_command(stance_iaa, tmp_path):
    command(stance_iaa, tmp_path, GAIT, "--format", "stance", "--contact", "rolling", "--threshold", "15",
            "--step-interval", "5", "--threads", "2")
    a = analysis(GAIT, contact="rolling", threshold=15.0, step_interval=5)
    assert a.contacts == ["ExternalForce_1", "ExternalForce_2"]  # named after the ExternalForces, as the command
    assert a.loaded.sum(axis=0).tolist() == [0, 6]  # the left foot in stance in 6 of the 8 frames
    # The states carry every muscle's states: the 92 muscles are contributors, in ForceSet order, as the command's.
    assert a.contributors[1:3] == ["glut_med1_r", "glut_med2_r"]
    assert not any("lacks" in w for w in a.warnings)
    check_against_command(a, tmp_path)
    labels, t, v = read_sto(tmp_path / "cmd_InducedAccelerations_induced_constraint_reactions.sto")
    assert np.array_equal(a.times, t)
    for contact, w in a.reactions.items():
        assert w.shape == (len(a.times), len(a.contributors), 6)
        for j, c in enumerate(a.contributors):
            names = [f"{c}_{contact}_{x}" for x in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")]
            assert np.array_equal(w[:, j, :], columns(labels, v, names)), (contact, c)
    assert a.loaded.dtype == np.bool_ and a.loaded.any()
    # Threads change nothing: bitwise the same numbers.
    b = analysis(GAIT, contact="rolling", threshold=15.0, step_interval=5, threads=2)
    assert np.array_equal(a.com, b.com) and np.array_equal(a.qdd, b.qdd)


def test_bad_inputs_raise_the_library_messages(tmp_path):
    with pytest.raises(ValueError, match="give states or coordinates"):
        stance.induced_accelerations(str(PENDULUM["model"]))
    with pytest.raises(stance.FileError, match="nope.sto"):
        stance.induced_accelerations(str(PENDULUM["model"]), states=str(tmp_path / "nope.sto"))
    with pytest.raises(ValueError, match="not inside the 46 rows"):
        analysis(PENDULUM, t0=0.5, t1=9.0)
    with pytest.raises(ValueError, match="policy must be"):
        analysis(PENDULUM, policy="magic")
    with pytest.raises(ValueError, match="policy must be"):  # checked before any file is read
        stance.induced_accelerations(str(tmp_path / "none.osim"), states="none.sto", policy="magic")
    with pytest.raises(RuntimeError, match="trial check 'com_vs_measured' failed"):
        # IK coordinates carry no muscle states: the muscles are not contributors, and the total
        # misses the measured GRF by their forces
        stance.induced_accelerations(str(GAIT["model"]), coordinates=str(RUNNING / "subject02_running_arms_ik.mot"),
                                     loads=str(GAIT["loads"]), threshold=15.0, t0=0.78, t1=0.88, strict=True)
    with pytest.raises(ValueError, match="unknown contact model .glue."):
        analysis(GAIT, contact="glue")


def test_running_example_runs(tmp_path):
    # examples/python/iaa_running.py as a user runs it: it prints the contributors and writes its plot.
    import os
    import sys
    from conftest import ROOT
    png = tmp_path / "iaa_running.png"
    run = subprocess.run([sys.executable, str(ROOT / "examples" / "python" / "iaa_running.py"), str(png)], check=True,
                         capture_output=True, text=True, env=dict(os.environ))
    assert "mean vertical acceleration in stance" in run.stdout
    assert "matplotlib is not installed" in run.stdout or png.stat().st_size > 10000


def test_coordinates_table_equals_the_command(stance_iaa, tmp_path):
    # q only (u from natural cubic splines): the pendulum's states without their speed columns.
    labels, t, v = read_sto(PENDULUM["states"])
    mot = tmp_path / "pendulum_q.mot"
    rows = "\n".join("\t".join(repr(x) for x in [t[r], v[r, 0], v[r, 1]]) for r in range(len(t)))
    mot.write_text(f"pendulum_q\nversion=1\nnRows={len(t)}\nnColumns=3\ninDegrees=no\nendheader\ntime\tq1\tq2\n{rows}\n")
    args = [stance_iaa, "--model", str(PENDULUM["model"]), "--coordinates", str(mot), "--controls", str(PENDULUM["controls"]),
            "--out", str(tmp_path), "--name", "cmd", "--report-coordinates", "all", "--in-degrees", "no", "--format", "stance",
            "--t0", "0.5", "--t1", "1.5"]
    subprocess.run(args, check=True, capture_output=True, text=True)
    a = stance.induced_accelerations(str(PENDULUM["model"]), coordinates=str(mot), controls=str(PENDULUM["controls"]),
                                     t0=0.5, t1=1.5)
    assert "spline" in a.kinematics
    check_against_command(a, tmp_path)
    with pytest.raises(stance.FileError, match="pendulum_q.mot"):  # the filter needs uniform rows; these are not
        stance.induced_accelerations(str(PENDULUM["model"]), coordinates=str(mot), lowpass=6.0)


def test_running_setup_equals_the_command(stance_iaa, tmp_path):
    # The bundled AnalyzeTool setup (rolling constraints, 15 N, OpenSim's policy, its force set and
    # controls) run by the command, every row; the same analysis from the files it names, in Python.
    # The contacts are named after the setup's constraints there and after the ExternalForces here.
    setup = RUNNING / "subject02_Setup_IAA_02_232.xml"
    subprocess.run([stance_iaa, "--setup", str(setup), "--states", str(GAIT["states"]), "--step-interval", "1",
                    "--format", "stance", "--out", str(tmp_path), "--name", "cmd", "--report-coordinates", "all",
                    "--in-degrees", "no"], check=True, capture_output=True, text=True)
    a = analysis(GAIT, contact="rolling", policy="opensim", threshold=15.0, t0=0.74, t1=1.02)
    assert len(a.times) == 36
    check_against_command(a, tmp_path)
    labels, t, v = read_sto(tmp_path / "cmd_InducedAccelerations_induced_constraint_reactions.sto")
    for contact, constraint in zip(a.contacts, ["right_foot_contact", "left_foot_contact"]):
        for j, c in enumerate(a.contributors):
            names = [f"{c}_{constraint}_{x}" for x in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")]
            assert np.array_equal(a.reactions[contact][:, j, :], columns(labels, v, names)), (contact, c)
    assert a.loaded.sum(axis=0).tolist() == [0, 32]  # as the command says: the left foot in 32 of 36 frames

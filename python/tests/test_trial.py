"""stance.Trial against the stance-iaa command with the same inputs: the command's files are the
reference (whole files, headers included, where the trial writes what the command writes)."""
import pathlib
import subprocess

import numpy as np
import pytest

import stance
from conftest import DATA, RUNNING, read_sto

SETUP = RUNNING / "subject02_Setup_IAA_02_232.xml"
STATES = RUNNING / "subject02_running_CMC_states_at_IAA_times.sto"
RAJAGOPAL = DATA / "running_rajagopal2016_subject01"


def run(stance_iaa, *flags):
    done = subprocess.run([stance_iaa, *map(str, flags)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_setup_trial_writes_the_command_files(stance_iaa, tmp_path):
    # OpenSim's running IAA setup as the command reads it: its constraints, times, step interval,
    # policy opensim, OpenSim's output format, and every muscle from the CMC states.
    summary = run(stance_iaa, "--setup", SETUP, "--states", STATES, "--step-interval", "1", "--out", tmp_path / "cmd")
    trial = stance.Trial(SETUP, states=STATES, step_interval=1)
    assert repr(trial).startswith("<stance.Trial model '")
    assert trial.contacts == ["right_foot_contact (calcn_r)", "left_foot_contact (calcn_l)"]
    a = stance.induced_accelerations(trial)
    written = a.write_opensim(tmp_path / "py")
    command_files = sorted(p.name for p in (tmp_path / "cmd").iterdir())
    assert command_files and set(command_files) <= {pathlib.Path(p).name for p in written}
    for name in command_files:
        assert (tmp_path / "py" / name).read_text() == (tmp_path / "cmd" / name).read_text(), name
    assert np.array_equal(trial.times, a.times) and len(a.times) == 36
    for contact, loaded in zip(a.contacts, a.loaded.sum(axis=0)):  # as the command's summary says
        assert f"contact '{contact}' on calcn_{contact[0]}: loaded in {loaded} of 36 frames" in summary
    assert "glut_med1_r" in a.contributors  # the muscles, natively, as the command computes them


def test_options_replace_the_trials_own(stance_iaa, tmp_path):
    run(stance_iaa, "--setup", SETUP, "--states", STATES, "--contact", "weld", "--policy", "paper", "--threshold", "20",
        "--step-interval", "3", "--format", "stance", "--out", tmp_path, "--name", "cmd")
    trial = stance.Trial(SETUP, states=STATES, step_interval=3)
    a = stance.induced_accelerations(trial, contact="weld", policy="paper", threshold=20.0)
    labels, t, v = read_sto(tmp_path / "cmd_InducedAccelerations_center_of_mass.sto")
    assert np.array_equal(a.times, t)
    for j, c in enumerate(a.contributors):
        assert np.array_equal(a.com[:, j, :], v[:, [labels.index(f"{c}_{x}") for x in "XYZ"]]), c
    # The trial itself is unchanged: its own analysis is the rolling one.
    rolling = stance.induced_accelerations(trial, qdd=False)
    assert rolling.qdd is None and not np.array_equal(rolling.com, a.com)


def test_muscle_forces_from_a_file_along_the_models_paths(stance_iaa, tmp_path):
    flags = ["--model", RAJAGOPAL / "subject01_RRA_Adjusted.osim", "--coordinates", RAJAGOPAL / "cmc_Kinematics_q.sto",
             "--loads", RAJAGOPAL / "externalLoads_run.xml", "--muscle-forces", RAJAGOPAL / "cmc_Actuation_force.sto",
             "--step-interval", "40", "--group", "soleus=soleus_r", "--group", "vasti=vasmed_r,vasint_r,vaslat_r"]
    run(stance_iaa, *flags, "--out", tmp_path, "--name", "cmd")
    trial = stance.Trial(model=RAJAGOPAL / "subject01_RRA_Adjusted.osim", coordinates=RAJAGOPAL / "cmc_Kinematics_q.sto",
                         loads=RAJAGOPAL / "externalLoads_run.xml", muscle_forces=RAJAGOPAL / "cmc_Actuation_force.sto",
                         step_interval=40, groups={"soleus": ["soleus_r"], "vasti": ["vasmed_r", "vasint_r", "vaslat_r"]})
    a = stance.induced_accelerations(trial)
    assert "soleus" in a.contributors and "vasti" in a.contributors
    labels, t, v = read_sto(tmp_path / "cmd_InducedAccelerations_center_of_mass.sto")
    assert np.array_equal(a.times, t)
    for j, c in enumerate(a.contributors):
        assert np.array_equal(a.com[:, j, :], v[:, [labels.index(f"{c}_{x}") for x in "XYZ"]]), c


def test_bad_inputs_name_the_keyword():
    with pytest.raises(ValueError, match="give states or coordinates, not both"):
        stance.Trial(model=RUNNING / "double_pendulum.osim", states=STATES, coordinates=RUNNING / "subject02_running_arms_ik.mot")
    with pytest.raises(ValueError, match="^threshold: must be >= 0 N"):
        stance.Trial(SETUP, states=STATES, threshold=-1.0)
    with pytest.raises(ValueError, match="lowpass applies to coordinates only"):
        stance.Trial(SETUP, states=STATES, lowpass=6.0)
    with pytest.raises(ValueError, match="unknown contact model 'glue'"):
        stance.Trial(SETUP, states=STATES, contact="glue")
    with pytest.raises(ValueError, match="muscles and groups select muscle contributors, and there are none"):
        stance.Trial(model=RUNNING / "double_pendulum.osim", states=RUNNING / "double_pendulum_states.sto",
                     groups={"soleus": ["soleus_r"]})
    with pytest.raises(ValueError, match="policy must be 'paper' or 'opensim'"):
        stance.Trial(SETUP, states=STATES, policy="simbody")
    with pytest.raises(stance.FileError, match="nope.xml: setup does not exist"):
        stance.Trial("nope.xml")


def test_strict_makes_a_probably_wrong_input_an_error():
    # IK coordinates carry no muscle states: 'total' lacks the 92 muscles, which strict refuses.
    ik = dict(model=RUNNING / "subject02_running_RRA_cycle02_sim02_07_v232.osim",
              coordinates=RUNNING / "subject02_running_arms_ik.mot", loads=RUNNING / "subject02_grf_HiFreq.xml",
              t0=0.78, t1=0.88)
    loose = stance.Trial(**ik)
    assert any("92 muscle contributors" in n for n in loose.not_computed)
    assert any("'total' lacks the forces of 92 muscles" in w for w in loose.warnings)
    with pytest.raises(RuntimeError, match="trial check 'com_vs_measured' failed"):
        stance.induced_accelerations(stance.Trial(**ik, strict=True))
    # Actuators without controls contribute 0: an error when the trial is built.
    with pytest.raises(RuntimeError, match=r"^strict: \d+ actuators and no controls file \(controls or the setup's"):
        stance.Trial(**ik, actuators=[RUNNING / "gait2392_CMC_Actuators_232.xml"], strict=True)


def test_muscle_tables_equal_the_command_files(stance_iaa, tmp_path):
    # gait2354's CMC states: tendon forces, lengths and moment arms, as --write-muscle-* write them.
    setup = DATA / "walking_gait2354_subject01" / "subject01_Setup_IAA.xml"
    run(stance_iaa, "--setup", setup, "--out", tmp_path, "--write-muscle-forces", tmp_path / "forces.sto",
        "--write-muscle-lengths", tmp_path / "lengths.sto", "--write-moment-arms", tmp_path / "arms")
    tables = stance.Trial(setup).muscle_tables(coordinates=["all"])
    labels, t, forces = read_sto(tmp_path / "forces.sto")
    assert labels == tables.muscles and len(labels) == 54
    assert np.array_equal(tables.times, t)
    assert tables.forces.shape == (len(t), 54) and np.array_equal(tables.forces, forces)
    assert np.array_equal(tables.lengths, read_sto(tmp_path / "lengths.sto")[2])
    files = sorted((tmp_path / "arms").iterdir())
    assert len(files) > 10
    for f in files:
        coordinate = f.name.split("_MomentArm_")[1][:-len(".sto")]
        assert np.array_equal(tables.moment_arms[coordinate], read_sto(f)[2]), coordinate
    # Without muscle states there are no tensions, but the paths still give lengths.
    ik = stance.Trial(model=DATA / "walking_gait2354_subject01" / "subject01_simbody_adjusted.osim",
                      coordinates=DATA / "walking_gait2354_subject01" / "subject01_walk1_Kinematics_q.sto", step_interval=10)
    bare = ik.muscle_tables()
    assert bare.forces is None and bare.lengths.shape == (len(ik.times), 54) and bare.moment_arms == {}

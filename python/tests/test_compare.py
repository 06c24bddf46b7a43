"""stance.compare_contact_models against the stance-compare command on the same files: the command's
printed tables (parsed here from its stdout, not by the module) are the reference, and every number
the module returns must print as the command prints it (3 decimals, the same rounding), so the
comparison is of text. The trials are scripts/demo's: the running trial's IK coordinates (15 Hz, the
demo's window), and the Rajagopal trial's CMC q, u, u-dot with muscle forces along the model's paths
and along MuscleAnalysis moment arms."""
import math
import subprocess

import numpy as np
import pytest

import stance
from conftest import DATA, RUNNING

HAMNER = dict(model=RUNNING / "subject02_running_RRA_cycle02_sim02_07_v232.osim", loads=RUNNING / "subject02_grf_HiFreq.xml",
              coordinates=RUNNING / "subject02_running_arms_ik.mot", lowpass=15.0, t0=0.72, t1=1.42)
RAJAGOPAL_DIR = DATA / "running_rajagopal2016_subject01"
RAJAGOPAL = dict(model=RAJAGOPAL_DIR / "subject01_RRA_Adjusted.osim", loads=RAJAGOPAL_DIR / "externalLoads_run.xml",
                 q=RAJAGOPAL_DIR / "cmc_Kinematics_q.sto", u=RAJAGOPAL_DIR / "cmc_Kinematics_u.sto",
                 udot=RAJAGOPAL_DIR / "cmc_Kinematics_dudt.sto")
GROUPS = {"soleus": ["soleus_r"], "vasti": ["vasint_r", "vaslat_r", "vasmed_r"], "gastrocnemius": ["gasmed_r", "gaslat_r"]}

FLAGS = dict(coordinates="--coordinates", q="--q", u="--u", udot="--udot", loads="--loads", lowpass="--lowpass", t0="--t0",
             t1="--t1", muscle_forces="--muscle-forces", moment_arms_dir="--moment-arms-dir", policy="--policy",
             threshold="--threshold", step_interval="--step-interval", models="--models")


def run_command(stance_compare, files, groups=None, **options):
    """stance-compare's stdout on the files, with the options as its flags."""
    args = [stance_compare, "--model", str(files["model"])]
    for key, value in {**files, **options}.items():
        if key != "model":
            args += [FLAGS[key], str(value)]
    for name, members in (groups or {}).items():
        args += ["--group", name + "=" + ",".join(members)]
    return subprocess.run(args, check=True, capture_output=True, text=True).stdout


def tables(stdout):
    """{table name: (column labels, {row label: [printed numbers]})} of the command's '## name: ...' tables."""
    out = {}
    blocks = stdout.split("\n## ")[1:]
    for block in blocks:
        lines = block.splitlines()
        name = lines[0].split(":")[0]
        if name in ("invariants", "checks"):
            continue
        header = lines[1].split()[1:]
        rows = {}
        for line in lines[2:]:
            if not line.strip():
                break
            label, *numbers = line.split()
            rows[label] = numbers
        out[name] = (header, rows)
    return out


def printed(values):
    return [f"{v:.3f}" for v in values]


def check_tables(c, stdout):
    t = tables(stdout)
    expected_tables = {"rms_difference", "rms_simulated", "nrmse", "late_stance"}
    first = c.analyses[c.models[0]]
    stance_of = [contact for i, contact in enumerate(c.contacts) if first.loaded[:, i].any()]  # a table per foot in stance
    expected_tables |= {"contributions_" + contact for contact in stance_of}
    assert set(t) == expected_tables
    for name, values, measured in (("rms_difference", c.rms_difference, None), ("rms_simulated", c.rms_simulated, c.rms_measured),
                                   ("nrmse", c.nrmse, None), ("late_stance", c.late_rms_difference, c.late_rms_measured)):
        header, rows = t[name]
        assert list(rows) == c.models + (["measured"] if measured is not None else []), name
        for i, model in enumerate(c.models):
            assert printed(values[i]) == rows[model], (name, model)
        if measured is not None:
            assert printed(measured) == rows["measured"], name
    for contact in c.contacts:
        if contact not in stance_of:
            assert np.isnan(c.contributions[contact]).all()
            continue
        header, rows = t["contributions_" + contact]
        names = c.contributors_shown[contact]
        assert header == [f"{n}.{axis}" for n in names for axis in "XY"]
        for i, model in enumerate(c.models):
            assert printed(c.contributions[contact][i, :, :2].ravel()) == rows[model], (contact, model)
    lines = stdout[stdout.index("## checks:"):].splitlines()[1:]
    mine = [f"{label}: {repr(check)[len('<stance.Check '):-1]}" for label, check in c.checks]
    assert mine == lines[:len(mine)]


def test_running_trial_equals_the_command(stance_compare):
    files = {k: v for k, v in HAMNER.items()}
    c = stance.compare_contact_models(str(files.pop("model")), **{k: (str(v) if k in ("loads", "coordinates") else v)
                                                                  for k, v in files.items()})
    check_tables(c, run_command(stance_compare, HAMNER))
    assert c.models == [line.split("\t")[0] for line in subprocess.run([stance_compare, "--list-models"], check=True,
                                                                       capture_output=True, text=True).stdout.splitlines()]
    assert c.contacts == ["calcn_r", "calcn_l"]
    m = len(c.models)
    assert c.rms_difference.shape == (m, 6) and c.rms_difference.dtype == np.float64
    assert c.nrmse.shape == (m, 4) and c.invariants.shape == (m, 3) and c.seconds.shape == (m,)
    assert c.contributions["calcn_r"].shape == (m, 3, 3)
    assert c.passed and not c.muscle_analyses
    # The analyses are the runs the tables summarize: the rolling model's mean vertical ankle
    # contribution over the right stance recomputed from its Analysis (loaded frames of calcn_r).
    a = c.analyses["rolling"]
    loaded = a.loaded[:, a.contacts.index("calcn_r")]
    mean = a.com[loaded, a.contributors.index("ankle_r"), :].mean(axis=0)
    np.testing.assert_allclose(mean, c.contributions["calcn_r"][0, 0], rtol=1e-12)  # the same sum, maybe another order


@pytest.mark.parametrize("moment_arms", [False, True])
def test_muscle_columns_equal_the_command(stance_compare, moment_arms):
    forces = RAJAGOPAL_DIR / ("cmc_MuscleAnalysis_TendonForce.sto" if moment_arms else "cmc_Actuation_force.sto")
    extra = dict(muscle_forces=forces, moment_arms_dir=RAJAGOPAL_DIR) if moment_arms else dict(muscle_forces=forces)
    models = ["rolling", "weld", "singlepoint"]
    c = stance.compare_contact_models(str(RAJAGOPAL["model"]), q=str(RAJAGOPAL["q"]), u=str(RAJAGOPAL["u"]),
                                      udot=str(RAJAGOPAL["udot"]), loads=str(RAJAGOPAL["loads"]), models=models, groups=GROUPS,
                                      **{k: str(v) for k, v in extra.items()})
    stdout = run_command(stance_compare, RAJAGOPAL, groups=GROUPS, models=",".join(models), **extra)
    check_tables(c, stdout)
    assert c.models == models
    assert set(GROUPS) <= set(c.muscle_columns)
    assert sorted(c.muscle_analyses) == sorted(models)
    # The muscle analysis splits the joint moments: the same total as the joint analysis.
    for model in models:
        joints, muscles = c.analyses[model], c.muscle_analyses[model]
        assert "joint_moments_minus_muscles" in muscles.contributors
        np.testing.assert_allclose(muscles.com[:, 0], joints.com[:, 0], rtol=0, atol=1e-9)


def test_bad_inputs_raise_with_the_librarys_messages():
    h = {k: str(v) for k, v in HAMNER.items() if k in ("loads", "coordinates")}
    model = str(HAMNER["model"])
    with pytest.raises(ValueError, match="unknown contact model 'rollin'"):
        stance.compare_contact_models(model, models=["rollin"], **h)
    with pytest.raises(ValueError, match="policy must be 'paper' or 'opensim'"):
        stance.compare_contact_models(model, policy="OpenSim", **h)
    with pytest.raises(ValueError, match="give coordinates or all of q, u and udot"):
        stance.compare_contact_models(model, loads=h["loads"])
    with pytest.raises(ValueError, match="moment_arms_dir and groups need muscle_forces"):
        stance.compare_contact_models(model, groups={"soleus": ["soleus_r"]}, **h)
    with pytest.raises(ValueError, match="least_squares"):
        stance.compare_contact_models(model, least_squares=[1.0, 2.0], **h)
    with pytest.raises(stance.FileError) as e:
        stance.compare_contact_models(model, loads=h["loads"], coordinates=str(RUNNING / "missing.mot"))
    assert e.value.file.endswith("missing.mot")


def test_a_model_object_and_threads_give_the_same_numbers():
    h = {k: v for k, v in HAMNER.items() if k != "model"}
    h = {k: (str(v) if k in ("loads", "coordinates") else v) for k, v in h.items()}
    one = stance.compare_contact_models(str(HAMNER["model"]), models=["rolling", "multipoint"], **h)
    two = stance.compare_contact_models(stance.read_osim(str(HAMNER["model"])), models=["rolling", "multipoint"], threads=2, **h)
    for name in ("rms_difference", "rms_simulated", "nrmse", "late_rms_difference", "invariants"):
        assert np.array_equal(getattr(one, name), getattr(two, name)), name
    assert np.array_equal(one.contributions["calcn_l"], two.contributions["calcn_l"])
    assert math.isclose(one.body_weight, one.mass * np.linalg.norm(one.model.gravity), rel_tol=1e-15)


def test_compare_example_runs(tmp_path):
    # examples/python/compare_contact_models.py as a user runs it: the nrmse table and the plot.
    import os
    import sys
    from conftest import ROOT
    png = tmp_path / "compare.png"
    run = subprocess.run([sys.executable, str(ROOT / "examples" / "python" / "compare_contact_models.py"), str(png)], check=True,
                         capture_output=True, text=True, env=dict(os.environ))
    assert "nrmse" in run.stdout and "rolling " in run.stdout
    assert "matplotlib is not installed" in run.stdout or png.stat().st_size > 10000


def test_to_pandas_without_pandas_says_what_to_install(monkeypatch):
    # pandas is optional: with it missing (a None entry in sys.modules makes its import fail), the
    # views raise ImportError naming the package, and nothing else needs it.
    import sys
    h = {k: (str(v) if k in ("loads", "coordinates") else v) for k, v in HAMNER.items() if k != "model"}
    c = stance.compare_contact_models(str(HAMNER["model"]), models=["rolling"], **h)
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match="python3-pandas"):
        c.to_pandas()
    with pytest.raises(ImportError, match="Analysis.to_pandas needs pandas"):
        c.analyses["rolling"].to_pandas()

"""Muscle contributors from files in stance.induced_accelerations against the stance-iaa command with
the same flags, on the bundled Rajagopal running trial (CMC states, forces and MuscleAnalysis moment
arms): muscle_forces= as --muscle-forces (each force along the model's own path), forces= with
moment_arms_dir= as --forces --moment-arms-dir (moment arms x forces), groups= as --group. The
command writes numbers that read back exactly (--format stance), so the test is exact equality."""
import subprocess

import numpy as np
import pytest

import stance
from conftest import DATA
from test_iaa import check_against_command

R = DATA / "running_rajagopal2016_subject01"
FILES = dict(model=R / "subject01_RRA_Adjusted.osim", states=R / "cmc_states.sto", loads=R / "externalLoads_run.xml")
GROUPS = {"vasti": ["vasint_r", "vaslat_r", "vasmed_r"], "soleus": ["soleus_r"]}


def command(stance_iaa, out, *flags):
    subprocess.run([stance_iaa, "--model", str(FILES["model"]), "--states", str(FILES["states"]), "--loads", str(FILES["loads"]),
                    "--out", str(out), "--name", "cmd", "--report-coordinates", "all", "--in-degrees", "no", "--format", "stance",
                    "--step-interval", "4"] + list(flags), check=True, capture_output=True, text=True)


def analysis(**options):
    return stance.induced_accelerations(str(FILES["model"]), states=str(FILES["states"]), loads=str(FILES["loads"]),
                                        step_interval=4, **options)


def test_muscle_forces_along_the_paths_equal_the_command(stance_iaa, tmp_path):
    forces = R / "cmc_Actuation_force.sto"
    command(stance_iaa, tmp_path, "--muscle-forces", str(forces))
    a = analysis(muscle_forces=str(forces))
    assert "soleus_r" in a.contributors
    check_against_command(a, tmp_path)
    # The states' own muscle states give other forces: the file's forces are what is used.
    s = analysis()
    assert not np.array_equal(s.com[:, s.contributors.index("soleus_r")], a.com[:, a.contributors.index("soleus_r")])


def test_moment_arm_files_with_groups_equal_the_command(stance_iaa, tmp_path):
    forces = R / "cmc_MuscleAnalysis_TendonForce.sto"
    command(stance_iaa, tmp_path, "--forces", str(forces), "--moment-arms-dir", str(R),
            *[arg for name, members in GROUPS.items() for arg in ("--group", f"{name}={','.join(members)}")])
    a = analysis(forces=str(forces), moment_arms_dir=str(R), groups=GROUPS)
    assert a.contributors[1:4] == ["vasti", "soleus", "other_muscles"]  # the groups in the dict's order
    assert any("without a moment-arm file" in n for n in a.not_computed)  # as the command's "not computed"
    assert any("'total' lacks the forces of the muscle forces on" in w for w in a.warnings)
    check_against_command(a, tmp_path)


def test_groups_along_the_paths_sum_their_muscles():
    forces = str(R / "cmc_Actuation_force.sto")
    single = analysis(muscle_forces=forces)
    grouped = analysis(muscle_forces=forces, groups=GROUPS)
    for name, members in GROUPS.items():
        parts = sum(single.com[:, single.contributors.index(m)] for m in members)
        # a sum of the same columns in another order: rounding of the superposition (2.2e-10 |terms|)
        np.testing.assert_allclose(grouped.com[:, grouped.contributors.index(name)], parts, rtol=0, atol=1e-9)


def test_bad_muscle_inputs_raise():
    with pytest.raises(ValueError, match="need both forces"):
        analysis(forces=str(R / "cmc_MuscleAnalysis_TendonForce.sto"))
    with pytest.raises(ValueError, match="not both"):
        analysis(muscle_forces=str(R / "cmc_Actuation_force.sto"), forces=str(R / "cmc_MuscleAnalysis_TendonForce.sto"),
                 moment_arms_dir=str(R))
    with pytest.raises(stance.FileError, match="nope.sto"):
        analysis(muscle_forces=str(R / "nope.sto"))

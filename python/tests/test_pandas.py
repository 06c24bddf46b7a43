"""The pandas views (Analysis.to_pandas, Comparison.to_pandas) against the module's arrays they are
made of: the same numbers, exactly, under the documented labels. pandas is optional: without it these
tests are skipped."""
import numpy as np
import pytest

import stance
from test_compare import HAMNER

pd = pytest.importorskip("pandas")


@pytest.fixture(scope="module")
def comparison():
    h = {k: (str(v) if k in ("loads", "coordinates") else v) for k, v in HAMNER.items() if k != "model"}
    return stance.compare_contact_models(str(HAMNER["model"]), models=["rolling", "weld"], **h)


def test_analysis_frame_is_one_row_per_frame_with_contributor_axis_columns(comparison):
    a = comparison.analyses["rolling"]
    df = a.to_pandas()
    assert df.index.name == "time" and np.array_equal(df.index.to_numpy(), a.times)
    assert df.columns.names == ["contributor", "axis"]
    assert list(df.columns.get_level_values("contributor").unique()) == a.contributors
    assert df.shape == (len(a.times), 3 * len(a.contributors))
    for j, name in enumerate(a.contributors):
        for k, axis in enumerate("XYZ"):
            assert np.array_equal(df[name, axis].to_numpy(), a.com[:, j, k]), (name, axis)
    assert np.array_equal(df.xs("Y", axis=1, level="axis").to_numpy(), a.com[:, :, 1])
    r = a.to_pandas("reactions", name="calcn_r")
    assert np.array_equal(r["total", "Fy"].to_numpy(), a.reactions["calcn_r"][:, 0, 1])
    assert np.array_equal(r["gravity", "Mz"].to_numpy(), a.reactions["calcn_r"][:, a.contributors.index("gravity"), 5])
    with pytest.raises(ValueError, match="'reactions' needs name="):
        a.to_pandas("reactions")
    with pytest.raises(ValueError, match="no coordinate accelerations"):
        a.to_pandas("qdd")
    with pytest.raises(ValueError, match="what must be"):
        a.to_pandas("accelerations")


def test_comparison_frame_is_one_row_per_model(comparison):
    c = comparison
    df = c.to_pandas()
    assert list(df.index) == c.models and df.index.name == "model"
    assert df.columns.names == ["table", "column"]
    assert np.array_equal(df["rms_difference"].to_numpy(), c.rms_difference)
    assert np.array_equal(df["nrmse"]["total"].to_numpy(), c.nrmse[:, 3])
    assert np.array_equal(df["late_stance", "Mz"].to_numpy(), c.late_rms_difference[:, 5])
    assert np.array_equal(df["contributions_calcn_l", "ankle_l.Y"].to_numpy(), c.contributions["calcn_l"][:, 0, 1])


def test_coordinate_accelerations_frame():
    from test_iaa import PENDULUM, analysis
    a = analysis(PENDULUM)
    df = a.to_pandas("qdd")
    assert df.columns.names == ["contributor", "coordinate"]
    assert list(df.columns.get_level_values("coordinate").unique()) == a.coordinates
    for j, name in enumerate(a.contributors):
        for i, coordinate in enumerate(a.coordinates):
            assert np.array_equal(df[name, coordinate].to_numpy(), a.qdd[:, j, i]), (name, coordinate)

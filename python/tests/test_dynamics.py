"""The module's core on NumPy arrays against independent references: the mass matrix of CRBA against
RNEA columns, ABA against RNEA, the Jacobians against finite differences of the poses, and the
library's errors as Python exceptions."""
import numpy as np
import pytest

import stance
from conftest import RUNNING

PENDULUM = RUNNING / "double_pendulum.osim"
GAIT = RUNNING / "subject02_running_RRA_cycle02_sim02_07_v232.osim"


@pytest.fixture(scope="module")
def gait():
    return stance.read_osim(str(GAIT))


def pose(model, seed):
    """A pose away from every symmetry: each coordinate moved by up to 0.3 rad (or m)."""
    return np.random.default_rng(seed).uniform(-0.3, 0.3, model.nq)


def test_model_names_and_sizes():
    m = stance.read_osim(PENDULUM)  # a pathlib.Path, or a str
    assert m.name == "double_pendulum" and m.file == str(PENDULUM)
    assert m.bodies == ["ground", "rod1", "rod2"]
    assert m.coordinates == ["q1", "q2"]
    assert (m.nq, m.nv) == (2, 2)
    assert m.total_mass == pytest.approx(2.0, rel=1e-15)  # two 1 kg rods in the file
    assert m.gravity.shape == (3,) and m.gravity.dtype == np.float64
    assert m.muscles == []  # the pendulum has no muscles


def test_muscle_names(gait):
    assert len(gait.muscles) == 92 and gait.muscles[0] == "glut_med1_r" and gait.muscles[-1] == "extobl_l"


def test_shapes_and_dtypes(gait):
    q = pose(gait, 1)
    n, nb = gait.nv, len(gait.bodies)
    expected = {
        "forward_kinematics": (stance.forward_kinematics(gait, q), (nb, 4, 4)),
        "crba": (stance.crba(gait, q), (n, n)),
        "rnea": (stance.rnea(gait, q, q, q), (n,)),
        "aba": (stance.aba(gait, q, q, q), (n,)),
        "center_of_mass": (stance.center_of_mass(gait, q), (3,)),
        "center_of_mass_jacobian": (stance.center_of_mass_jacobian(gait, q), (3, n)),
        "point_jacobian": (stance.point_jacobian(gait, q, "calcn_r", [0.1, 0.0, 0.0]), (3, n)),
    }
    for name, (array, shape) in expected.items():
        assert array.shape == shape, name
        assert array.dtype == np.float64, name
        assert array.flags["C_CONTIGUOUS"], name


def test_mass_matrix_is_rnea_columns_and_positive_definite(gait):
    # Column j of M is rnea(q, 0, e_j) - rnea(q, 0, 0): two independent algorithms, equal to double
    # rounding (measured 2.0e-15 of the largest entry on this 37-coordinate, 21-body model); 1e-10
    # is the double-algebra tolerance of the project, far below any wrong term.
    q = pose(gait, 2)
    M = stance.crba(gait, q)
    zero = np.zeros(gait.nv)
    bias = stance.rnea(gait, q, zero, zero)
    columns = np.column_stack([stance.rnea(gait, q, zero, e) - bias for e in np.eye(gait.nv)])
    scale = np.abs(M).max()
    assert np.abs(M - columns).max() <= 1e-10 * scale
    assert np.array_equal(M, M.T)  # CRBA fills both triangles with the same numbers
    assert np.linalg.eigvalsh(M).min() > 0.0


def test_aba_inverts_rnea(gait):
    # aba(rnea(qdd)) == qdd: relative 1e-10. The error is bounded by cond(M) ε: cond(M) is 1.2e5 at
    # these poses, so ~3e-11 at worst; measured 3.3e-14.
    rng = np.random.default_rng(3)
    q, u, qdd = pose(gait, 3), rng.uniform(-2, 2, gait.nv), rng.uniform(-5, 5, gait.nv)
    tau = stance.rnea(gait, q, u, qdd)
    assert np.abs(stance.aba(gait, q, u, tau) - qdd).max() <= 1e-10 * np.abs(qdd).max()


def test_jacobians_are_derivatives_of_the_poses(gait):
    # Central differences, h = 1e-6: truncation ~h^2 |p'''| ~ 1e-12 m, rounding ~1e-16 m / h = 1e-10;
    # 1e-8 is far below any column (~0.1-1 m/rad) so a wrong column fails.
    q, h = pose(gait, 4), 1e-6
    body = gait.bodies.index("calcn_r")
    point = np.array([0.1, -0.02, 0.03])

    def p(qq):
        X = stance.forward_kinematics(gait, qq)[body]
        return X[:3, :3] @ point + X[:3, 3]

    J_fd = np.column_stack([(p(q + h * e) - p(q - h * e)) / (2 * h) for e in np.eye(gait.nv)])
    assert np.abs(stance.point_jacobian(gait, q, "calcn_r", point) - J_fd).max() < 1e-8
    assert np.array_equal(stance.point_jacobian(gait, q, body, point), stance.point_jacobian(gait, q, "calcn_r", point))
    Jc_fd = np.column_stack([(stance.center_of_mass(gait, q + h * e) - stance.center_of_mass(gait, q - h * e)) / (2 * h)
                             for e in np.eye(gait.nv)])
    assert np.abs(stance.center_of_mass_jacobian(gait, q) - Jc_fd).max() < 1e-8


def test_ground_is_the_identity_and_poses_are_rigid(gait):
    X = stance.forward_kinematics(gait, pose(gait, 5))
    assert np.array_equal(X[0], np.eye(4))
    for T in X:
        assert np.abs(T[:3, :3] @ T[:3, :3].T - np.eye(3)).max() < 1e-14  # rotations to rounding
        assert np.array_equal(T[3], [0.0, 0.0, 0.0, 1.0])


def test_missing_file_raises_file_error_naming_it(tmp_path):
    missing = tmp_path / "missing.osim"
    with pytest.raises(stance.FileError, match="missing.osim: cannot open file") as e:
        stance.read_osim(str(missing))
    assert e.value.file == str(missing)
    assert isinstance(e.value, RuntimeError)


def test_malformed_file_names_its_line(tmp_path):
    bad = tmp_path / "bad.osim"
    bad.write_text('<?xml version="1.0"?>\n<OpenSimDocument Version="40000">\n<Model name="m">\n</OpenSimDocument>\n')
    with pytest.raises(stance.FileError) as e:
        stance.read_osim(str(bad))
    assert e.value.file == str(bad) and e.value.line > 0
    assert str(e.value).startswith(f"{bad}:{e.value.line}")


def test_wrong_size_q_raises_the_library_message():
    m = stance.read_osim(str(PENDULUM))
    with pytest.raises(ValueError, match="q has size 3, but the model 'double_pendulum' has 2 coordinates"):
        stance.crba(m, np.zeros(3))
    with pytest.raises(ValueError, match="has 2 coordinates"):
        stance.rnea(m, np.zeros(2), np.zeros(2), np.zeros(5))
    with pytest.raises(ValueError, match="body 'nope'"):
        stance.point_jacobian(m, np.zeros(2), "nope")
    with pytest.raises(ValueError, match="point has size 2, expected 3"):
        stance.point_jacobian(m, np.zeros(2), 1, [0.0, 1.0])

"""The runtime LinearModel: matrices, state space, LaTeX, and no SymPy."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import motoride


def test_import_does_not_load_sympy_or_scipy():
    code = (
        "import sys, motoride; motoride.model(); "
        "print(sorted(m for m in ('sympy', 'scipy', 'motoride.derivation') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_import_loads_numpy_with_the_first_name_that_needs_it():
    code = (
        "import sys, motoride\n"
        "before = 'numpy' in sys.modules\n"
        "from motoride import simulate, Sine\n"
        "print(before, 'numpy' in sys.modules, simulate.__module__, Sine.__module__,"
        " set(motoride.__all__) <= set(dir(motoride)))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == [
        "False",
        "True",
        "motoride.simulation.drive",
        "motoride.roads.basic",
        "True",
    ]
    for name in motoride.__all__:
        assert getattr(motoride, name) is not None
    with pytest.raises(AttributeError, match="module 'motoride' has no attribute 'nothing'"):
        motoride.nothing  # noqa: B018


def test_castor_override_and_coordinates():
    bike = motoride.model(castor_deg=31)
    assert bike.coordinates == ("z_usf", "z_usr", "z_v", "z_s", "theta", "z_h")
    assert bike.inputs == ("xi_f", "xi_r")
    assert bike.parameters["castor_deg"] == 31.0
    assert bike.parameters["k_1"] == 18000.0  # Table 1
    assert "castor_deg=31" in repr(bike)
    with pytest.raises(TypeError):
        bike.parameters["k_1"] = 1.0
    with pytest.raises(ValueError):
        bike.K[0, 0] = 1.0


def test_state_space_reproduces_the_second_order_equations():
    """A x + B U, lower half, equals M^-1 (K_u u + C_u u' - C q' - K q) for random x, U."""
    bike = motoride.model(c_tf=300.0, c_tr=250.0)
    ss = bike.state_space()
    n = bike.n
    rng = np.random.default_rng(1)
    x, U = rng.normal(size=2 * n), rng.normal(size=4)
    q, qd, u, ud = x[:n], x[n:], U[:2], U[2:]
    qdd = np.linalg.inv(bike.M) @ (bike.K_u @ u + bike.C_u @ ud - bike.C @ qd - bike.K @ q)
    xdot = ss.A @ x + ss.B @ U
    np.testing.assert_allclose(xdot[:n], qd, rtol=1e-14)
    np.testing.assert_allclose(xdot[n:], qdd, rtol=1e-12)
    for quantity, expected in (("displacement", q), ("velocity", qd), ("acceleration", qdd)):
        C_y, D_y = ss.output(quantity)
        np.testing.assert_allclose(C_y @ x + D_y @ U, expected, rtol=1e-12)
    assert ss.states[:n] == bike.coordinates and ss.states[n] == "z_usf_dot"
    assert ss.inputs == ("xi_f", "xi_r", "xi_f_dot", "xi_r_dot")
    with pytest.raises(motoride.ModelError, match="unknown quantity 'jerk'"):
        ss.output("jerk")


def test_state_space_batches():
    batch = motoride.model(castor_deg=np.array([27.0, 35.0]))
    ss = batch.state_space()
    assert ss.A.shape == (2, 12, 12) and ss.B.shape == (2, 12, 4)
    single = motoride.model(castor_deg=35.0).state_space()
    np.testing.assert_allclose(ss.A[1], single.A, rtol=1e-14)


def test_latex_comes_from_the_generated_module():
    bike = motoride.model()
    assert bike.latex("M").startswith(r"\begin{bmatrix}m_{usf}")
    assert r"\dot{z}_{usf}" in bike.latex("T")
    assert r"\cos^{2}" in bike.latex("def_k_sf")
    for q in bike.coordinates:
        assert f"eom_{q}" in bike.latex_names()
    with pytest.raises(motoride.ModelError, match="unknown formula 'X'.*allowed are"):
        bike.latex("X")


def test_unknown_model():
    with pytest.raises(motoride.ModelError, match="unknown model 'car': give one of half_car"):
        motoride.model("car")


def test_other_models():
    car = motoride.model("quarter_car")
    assert car.coordinates == ("z_us", "z_s") and car.inputs == ("xi",)
    half = motoride.model("half_car", k_sf=20000)
    assert half.coordinates == ("z_usf", "z_usr", "z_s", "theta")
    assert half.K[0, 0] == 20000 + 130000


def test_with_parameters_keeps_the_rest():
    bike = motoride.model(k_v=12000).with_parameters(castor_deg=30)
    assert bike.parameters["k_v"] == 12000 and bike.parameters["castor_deg"] == 30


def test_one_parameter_set_is_one_model_object():
    # A model never changes (read-only arrays, a read-only parameter mapping), so the
    # same set is made once and keeps its eigenvalues; other sets and batches are new.
    bike = motoride.model()
    assert motoride.model(castor_deg=bike.parameters["castor_deg"]) is bike
    assert motoride.model(castor_deg=31.0) is not bike
    batch = motoride.model(castor_deg=np.array([27.0, 31.0]))
    assert batch is not motoride.model(castor_deg=np.array([27.0, 31.0]))
    assert not bike.M.flags.writeable and not bike.state_space().A.flags.writeable
    with pytest.raises(TypeError):
        bike.parameters["castor_deg"] = 31.0


def test_output_matrices_are_the_callers_own():
    # The rows of a list of names are worked out once per model; each call still gets
    # arrays of its own.  Displacement and velocity rows pick a state: x = (q, q').
    bike = motoride.model()
    names = ["displacement:theta", "velocity:theta", "acceleration:theta"]
    C, D = bike.output_matrices(names)
    i, n = bike.coordinates.index("theta"), bike.n
    expected = np.zeros((2, 2 * n))
    expected[0, i] = expected[1, n + i] = 1.0
    np.testing.assert_array_equal(C[:2], expected)
    ss = bike.state_space()
    C_a, D_a = ss.output("acceleration")
    np.testing.assert_array_equal(C[2], ss.A[n + i])  # q'' is row n + i of x' = A x + B U
    np.testing.assert_array_equal(C[2], C_a[i])
    C[:] = 7.0
    D[:] = 7.0
    again, d_again = bike.output_matrices(names)
    np.testing.assert_array_equal(again[:2], expected)
    assert not np.any(d_again[:2]) and np.array_equal(d_again[2], D_a[i])


def test_members_and_parts_keep_the_module_their_model_was_made_from(tmp_path, monkeypatch):
    """A model named by a file keeps its derivation: its members and the parts a big batch
    is worked through in use the same generated module even if the file changes."""
    from motoride.models import linear as linear_model

    path = tmp_path / "my_quarter_car_generated.py"
    import motoride.generated.quarter_car as generated

    shipped = Path(generated.__file__)
    path.write_text(shipped.read_text())
    batch = motoride.model(str(path), k_s=np.linspace(15000.0, 25000.0, 5))
    path.write_text(shipped.read_text() + "\n# edited since\n")  # a new module if reloaded
    monkeypatch.setattr(linear_model, "_PART_MEMBERS", 2)
    parts = list(batch.parts())
    assert len(parts) == 3
    assert all(part._module is batch._module for part in parts)
    assert batch.member(1)._module is batch._module
    assert batch.subset([0, 4])._module is batch._module
    expected = np.linalg.eigvals(batch.state_space().A)
    assert motoride.model(str(path))._module is not batch._module
    np.testing.assert_array_equal(np.sort_complex(batch.eigenvalues()), np.sort_complex(expected))

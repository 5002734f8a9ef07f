"""Joint friction of the plant (hoctl.sim.friction): the URDF's coefficients, the free motion of
a pendulum against independent integrations, sticking, the implicit step's optimality
conditions, stiff arms, the two loops, batches and bad input."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import hoctl
from hoctl.controllers import Controller, ControllerParams
from hoctl.errors import HoctlError
from hoctl.scenario import Scenario
from hoctl.sim import Friction
from hoctl.trajectories import Constant

M_BOB, L_ARM, G = 1.5, 0.4, 9.81
I_BOB = M_BOB * L_ARM**2


def _pendulum(tmp_path, damping: float, friction: float):
    urdf = f"""<robot name="pendulum">
  <link name="base"/>
  <link name="bob"><inertial><origin xyz="0 0 {-L_ARM}"/><mass value="{M_BOB}"/>
    <inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="hinge" type="revolute"><parent link="base"/><child link="bob"/>
    <axis xyz="0 1 0"/><limit effort="10" velocity="20" lower="-3.1" upper="3.1"/>
    <dynamics damping="{damping}" friction="{friction}"/></joint>
</robot>"""
    path = tmp_path / "pendulum.urdf"
    path.write_text(urdf)
    return hoctl.load_robot(path)


class Zero(Controller):
    """No torque: the free motion."""

    name = "zero-torque"
    Params = ControllerParams

    def compute(self, t, q, dq, ref):
        return np.zeros_like(q)


def _free(robot, T, dt, q0, **kwargs):
    n = robot.nv
    return hoctl.simulate(
        robot, Zero(robot), Constant(np.full(n, q0)), T=T, dt=dt, q0=np.full(n, q0),
        dq0=np.zeros(n), max_error=10.0, **kwargs,
    )  # fmt: skip


def test_urdf_coefficients_reach_the_plant():
    robot = hoctl.load_robot("xarm7")
    res = Scenario.for_robot(robot).run("pd", robot, T=0.05)
    fr = res.meta["friction"]
    assert fr["model"] == "smooth"
    np.testing.assert_array_equal(fr["damping"], robot.model.damping[: robot.nv])
    np.testing.assert_array_equal(fr["coulomb"], robot.model.friction[: robot.nv])
    assert fr["damping"] == [10.0, 10.0, 5.0, 5.0, 5.0, 2.0, 2.0]
    assert fr["coulomb"] == [1.0] * 7
    off = Scenario.for_robot(robot, friction="none").run("pd", robot, T=0.05)
    assert off.meta["friction"] is None
    assert hoctl.paper_scenario().run("smc", T=0.01).meta["friction"] is None


def test_pendulum_smooth_law_matches_an_independent_integration(tmp_path):
    b, fc, vs = 0.08, 0.12, 0.05
    robot = _pendulum(tmp_path, b, fc)

    def rhs(t, y):
        q, v = y
        return [v, (-M_BOB * G * L_ARM * np.sin(q) - b * v - fc * np.tanh(v / vs)) / I_BOB]

    ref = solve_ivp(rhs, (0, 3.0), [1.0, 0.0], method="DOP853", rtol=1e-13, atol=1e-13,
                    dense_output=True)  # fmt: skip
    res = _free(robot, 3.0, 1e-4, 1.0, friction=Friction(velocity_scale=vs))
    assert res.meta["friction"]["velocity_scale"] == vs
    np.testing.assert_allclose(res.q[:, 0], ref.sol(res.t)[0], rtol=0, atol=1e-6)
    # second order: ten times the step, a hundred times the error (within 20 %)
    coarse = _free(robot, 3.0, 1e-3, 1.0, friction=Friction(velocity_scale=vs))
    e_fine = np.abs(res.q[:, 0] - ref.sol(res.t)[0]).max()
    e_coarse = np.abs(coarse.q[:, 0] - ref.sol(coarse.t)[0]).max()
    assert 80 < e_coarse / e_fine < 120


def _coulomb_reference(b, fc, q0, T):
    """The sign law, integrated between the velocity's zeros; at rest, the pendulum sticks
    once gravity is within f_c."""
    t, y, sgn, segments = 0.0, np.array([q0, 0.0]), -np.sign(np.sin(q0)), []
    while t < T:
        if abs(M_BOB * G * L_ARM * np.sin(y[0])) <= fc:
            segments.append((t, T, y[0]))
            break

        def rhs(t, y, sgn=sgn):
            return [y[1], (-M_BOB * G * L_ARM * np.sin(y[0]) - b * y[1] - fc * sgn) / I_BOB]

        def rest(t, y):
            return y[1]

        rest.terminal, rest.direction = True, -sgn
        sol = solve_ivp(rhs, (t, T), y, method="DOP853", rtol=1e-12, atol=1e-12, events=rest,
                        dense_output=True)  # fmt: skip
        segments.append((t, sol.t[-1], sol.sol))
        t, y, sgn = sol.t[-1], np.array([sol.y[0, -1], 0.0]), -sgn

    def q_at(tt):
        out = np.empty_like(tt)
        for t0, t1, what in segments:
            mask = (tt >= t0) & (tt <= t1)
            out[mask] = what if np.isscalar(what) else what(tt[mask])[0]
        return out

    return q_at, segments


def test_pendulum_stick_slip_law_swings_then_sticks(tmp_path):
    b, fc = 0.08, 0.6
    robot = _pendulum(tmp_path, b, fc)
    q_at, segments = _coulomb_reference(b, fc, 1.0, 4.0)
    assert len(segments) == 5 and np.isscalar(segments[-1][2])  # four swings, then at rest
    # time-stepping (euler): first order; the IMEX step (rk4): more accurate, order ~½ at the
    # instants the velocity reverses
    for integrator, dt, tol in (("euler", 1e-3, 3e-3), ("euler", 1e-4, 3e-4),
                                ("rk4", 1e-3, 2e-4), ("rk4", 1e-4, 6e-5)):  # fmt: skip
        res = _free(robot, 4.0, dt, 1.0, friction="stick-slip", integrator=integrator)
        np.testing.assert_allclose(res.q[:, 0], q_at(res.t), rtol=0, atol=tol)
        tail = res.t > segments[-1][0] + 0.1
        assert np.all(res.dq[tail, 0] == 0.0)  # exactly at rest
        assert np.ptp(res.q[tail, 0]) == 0.0
    # the smooth law creeps where the stick-slip law holds
    smooth = _free(robot, 4.0, 1e-3, 1.0, friction=Friction(velocity_scale=1e-3))
    assert np.ptp(smooth.q[-500:, 0]) > 1e-5


def test_held_below_the_friction_stays_put(tmp_path):
    robot = _pendulum(tmp_path, 0.0, 0.6)  # Coulomb friction only
    q0 = 0.05  # gravity torque 5.886 sin 0.05 = 0.29 N·m < 0.6 N·m
    for integrator in ("euler", "rk4"):
        res = _free(robot, 1.0, 1e-3, q0, friction="stick-slip", integrator=integrator)
        assert np.all(res.q[:, 0] == q0) and np.all(res.dq[:, 0] == 0.0)
    moving = _free(robot, 1.0, 1e-3, 0.3, friction="stick-slip", integrator="euler")
    assert abs(moving.q[-1, 0] - 0.3) > 0.05  # 1.74 N·m > 0.6 N·m: it slides


def test_dissipation_never_adds_energy(tmp_path):
    robot = _pendulum(tmp_path, 0.3, 0.2)
    for kwargs in ({}, {"integrator": "euler"}, {"integrator": "euler", "friction": "stick-slip"},
                   {"friction": "stick-slip"}):  # fmt: skip
        res = _free(robot, 3.0, 1e-3, 1.2, **kwargs)
        energy = 0.5 * I_BOB * res.dq[:, 0] ** 2 - M_BOB * G * L_ARM * np.cos(res.q[:, 0])
        assert np.all(np.diff(energy) <= 1e-9), kwargs


def _kkt(W, v0, s, D, F, vs, V, stick):
    """The optimality conditions' largest violation, as an impulse [N·m·s]."""
    r = W @ (V - v0) + s * D * V  # = −s φ(V)
    if not stick:
        return np.abs(r + s * F * np.tanh(V / vs)).max()
    slide = V != 0
    err = np.abs(-r[slide] - s * F[slide] * np.sign(V[slide])).max(initial=0.0)
    return max(err, np.max(np.abs(r[~slide]) - s * F[~slide], initial=0.0))


@pytest.mark.parametrize("stick", [False, True])
def test_implicit_step_solves_its_optimality_conditions(stick):
    from hoctl.sim.friction_kernels import implicit_step

    rng = np.random.default_rng(3)
    for trial in range(40):
        n = int(rng.integers(1, 9))
        A = rng.normal(size=(n, n))
        W = A @ A.T + 10.0 ** rng.uniform(-4, 0) * np.eye(n)  # condition numbers up to ~1e6
        v0 = rng.normal(0, 1.0, n)
        D, F = rng.uniform(0, 10, n), rng.uniform(0, 2, n) * (rng.random(n) < 0.8)
        s, vs = 10.0 ** rng.uniform(-5, -2), 10.0 ** rng.uniform(-3, -1)
        V = v0[None].copy()
        implicit_step(W[None], V, s, D, F, vs, stick, np.ones(1, bool), True)
        rounding = 1e-13 * n * np.abs(W).max() * max(1.0, np.abs(v0).max())
        assert _kkt(W, v0, s, D, F, vs, V[0], stick) <= rounding, trial


def test_stiff_arm_stays_stable_and_converges():
    """xarm7's wrist: b/I = 1.5e4 1/s, beyond an explicit 1 ms step; the implicit friction
    keeps it stable and accurate at 1 ms, and the step converges (below order 2 on the stiff
    joints, as IMEX methods do there)."""
    robot = hoctl.load_robot("xarm7")
    runs = {dt: _free(robot, 0.5, dt, 0.3) for dt in (1e-3, 5e-4, 2.5e-4)}
    assert not any(r.diverged for r in runs.values())
    q = {dt: r.q[:: round(1e-3 / dt)] for dt, r in runs.items()}
    e1, e2 = np.abs(q[1e-3] - q[2.5e-4]).max(), np.abs(q[5e-4] - q[2.5e-4]).max()
    assert e1 < 1e-5
    assert e1 / e2 > 1.5
    # the velocity integrates to the position (a split step would break this)
    r = runs[2.5e-4]
    fd = np.gradient(r.q, r.t, axis=0)
    assert np.abs(fd - r.dq)[5:-5].max() < 2e-3


@pytest.mark.parametrize("integrator,law", [("rk4", "urdf"), ("euler", "urdf"),
                                            ("euler", "stick-slip"), ("rk4", "stick-slip")])  # fmt: skip
@pytest.mark.parametrize("name", ["smc", "hosmc-nna"])
def test_compiled_and_numpy_loops_agree_with_friction(name, integrator, law, monkeypatch):
    """The single run's compiled friction step (its arithmetic in kernels), and the generic one
    the loop falls back to without views of Pinocchio's data, give the NumPy loop's numbers."""
    import hoctl.sim.pinocchio_compiled as compiled_mod

    robot = hoctl.load_robot("z1")
    sc = Scenario.for_robot(robot, integrator=integrator, friction=law)
    built = []
    single = compiled_mod._SingleFriction
    monkeypatch.setattr(compiled_mod, "_SingleFriction", lambda *a: built.append(1) or single(*a))
    a = sc.run(name, robot, T=0.5)
    assert built  # the compiled friction step ran
    b = sc.run(name, robot, T=0.5, compiled=False)
    assert (
        a.meta["integrator"]
        == b.meta["integrator"]
        == ("imex-ars222" if integrator == "rk4" else "time-stepping")
    )
    monkeypatch.setattr(compiled_mod, "live_view", lambda call, view: None)
    c = sc.run(name, robot, T=0.5)
    assert len(built) == 1  # (not without the views)
    for field in ("q", "dq", "tau", "tau_cmd"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
        np.testing.assert_array_equal(getattr(c, field), getattr(b, field))
    assert a.meta["friction"] == b.meta["friction"]


def test_compiled_friction_step_with_a_control_period_of_several_plant_steps():
    robot = hoctl.load_robot("panda")
    sc = Scenario.for_robot(robot, T=0.5, control_dt=5e-3)
    a, b = (sc.run("hosmc-nna", robot, compiled=c) for c in (True, False))
    assert a.meta["friction"]["model"] == "smooth"
    for field in ("q", "dq", "tau", "tau_cmd"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


def test_batch_rows_equal_single_runs_with_friction():
    robot = hoctl.load_robot("z1")
    sc = Scenario.for_robot(robot)
    ctrl = sc.controller("smc", robot)
    ref = sc.build_reference(robot)
    q0 = ref.evaluate(np.zeros(1))[0][0] + np.array([[0.05], [-0.08], [0.02]]) * np.ones(robot.nv)
    for compiled in (True, False):
        batch = hoctl.simulate(robot, ctrl, ref, T=0.3, q0=q0, batch=3, compiled=compiled)
        for k in range(3):
            one = hoctl.simulate(robot, ctrl, ref, T=0.3, q0=q0[k], compiled=compiled)
            np.testing.assert_allclose(batch.q[:, k], one.q, rtol=1e-12, atol=1e-12)


def test_overrides_per_joint():
    robot = hoctl.load_robot("xarm7")
    fr = Friction(damping={"joint7": 0.5}, coulomb=0.0).resolve(robot)
    assert fr.damping.tolist() == [10.0, 10.0, 5.0, 5.0, 5.0, 2.0, 0.5]
    assert fr.coulomb.tolist() == [0.0] * 7
    assert Friction(damping=0.0, coulomb=0.0).resolve(robot) is None  # frictionless
    panda = hoctl.load_robot("panda")
    res = _free(panda, 0.01, 1e-3, 0.0, friction=Friction(coulomb=[0.5] * 7), check_limits=False)
    assert res.meta["friction"]["coulomb"] == [0.5] * 7
    assert res.meta["friction"]["damping"] == pytest.approx([0.003] * 7)


def test_friction_torque_of_each_law():
    robot = hoctl.load_robot("xarm7")
    v = np.linspace(-0.05, 0.05, 7)
    smooth = Friction(velocity_scale=0.02).resolve(robot)
    np.testing.assert_allclose(
        smooth.torque(v), -smooth.damping * v - np.tanh(v / 0.02), rtol=1e-15, atol=1e-15
    )
    stick = Friction(model="stick-slip").resolve(robot)
    assert stick.torque(v).tolist() == (-stick.damping * v - np.sign(v)).tolist()
    assert stick.torque(np.zeros((2, 7))).shape == (2, 7)


def test_design_accounts_for_the_friction():
    robot = hoctl.load_robot("z1")
    blind = Scenario.for_robot(robot, friction_compensation="off")
    with_f = blind.design_controller("smc", robot)
    without = blind.replace(friction="none").design_controller("smc", robot)
    assert np.all(with_f.bounds.unknown > without.bounds.unknown)
    # compensated (the nominal mode's default): the friction leaves the bound
    nominal = Scenario.for_robot(robot, uncertainty="nominal")
    comp = nominal.design_controller("smc", robot).bounds.unknown
    bare = nominal.replace(friction="none").design_controller("smc", robot).bounds.unknown
    np.testing.assert_allclose(comp, bare, rtol=0.05)
    xarm = hoctl.load_robot("xarm7")
    off = Scenario.for_robot(xarm, friction_compensation="off")
    warnings = off.design_controller("pd", xarm).warnings
    assert any("joint7: its friction" in w and "--armature" in w for w in warnings)
    assert not any("its friction" in w for w in off.replace(
        friction_compensation="on").design_controller("pd", xarm).warnings)  # fmt: skip


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"model": "viscous"}, "Friction.model must be one of smooth, stick-slip"),
        ({"velocity_scale": 0.0}, "velocity_scale must be > 0"),
        ({"velocity_scale": "fast"}, "velocity_scale must be a number"),
    ],
)
def test_bad_friction_parameters(kwargs, match):
    with pytest.raises(HoctlError, match=match):
        Friction(**kwargs)


def test_bad_friction_values_name_the_fix():
    robot = hoctl.load_robot("xarm7")
    with pytest.raises(HoctlError, match="no joint 'wrist'; the joints are joint1"):
        Friction(damping={"wrist": 1.0}).resolve(robot)
    with pytest.raises(HoctlError, match="must be finite and >= 0"):
        Friction(coulomb=-1.0).resolve(robot)
    with pytest.raises(HoctlError, match="one number, 7 numbers"):
        Friction(damping=[1.0, 2.0]).resolve(robot)
    with pytest.raises(HoctlError, match="friction must be 'urdf', 'none'"):
        _free(robot, 0.01, 1e-3, 0.0, friction="coulomb")
    with pytest.raises(HoctlError, match="friction must be 'urdf', 'none'"):
        Scenario.for_robot(robot, friction=0.3)


def test_friction_flags_on_the_command_line(tmp_path, capsys):
    import json

    from hoctl.cli import main

    base = ["simulate", "--robot", "xarm7", "--controller", "pd", "--T", "0.05", "--json"]
    assert main([*base, "--no-friction"]) == 0
    assert json.loads(capsys.readouterr().out)["friction"] is None
    assert main([*base, "--friction-model", "stick-slip", "--damping", "joint7=0.5",
                 "--coulomb", "0.1"]) == 0  # fmt: skip
    fr = json.loads(capsys.readouterr().out)["friction"]
    assert fr["model"] == "stick-slip" and fr["coulomb"] == [0.1] * 7
    assert fr["damping"] == [10.0, 10.0, 5.0, 5.0, 5.0, 2.0, 0.5]
    assert main([*base, "--no-friction", "--damping", "1"]) == 2
    assert "--no-friction and --friction-model/--damping/--coulomb" in capsys.readouterr().err
    assert main([*base, "--coulomb", "joint7=-1"]) == 2
    assert "a friction is a number >= 0" in capsys.readouterr().err
    assert main([*base, "--damping", "wrist=1"]) == 2
    assert "no joint 'wrist'" in capsys.readouterr().err


def test_info_shows_the_urdf_friction(capsys):
    import json

    from hoctl.cli import main

    assert main(["info", "xarm7", "--json"]) == 0
    joints = json.loads(capsys.readouterr().out)["joints"]
    assert [j["damping"] for j in joints] == [10.0, 10.0, 5.0, 5.0, 5.0, 2.0, 2.0]
    assert [j["friction"] for j in joints] == [1.0] * 7
    assert main(["info", "xarm7"]) == 0
    text = capsys.readouterr().out
    assert "damping [N·m·s/rad]" in text and "the plant of every run applies them" in text
    assert main(["info", "ur5"]) == 0
    assert "the plant of every run applies them" not in capsys.readouterr().out

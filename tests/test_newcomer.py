"""What a newcomer meets in the first hour: output that stays once written, units per joint
type, model knowledge that cannot be mistaken, and clear divergence output."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hoctl.cli import main

#: PD with gains far too low for the paper's arm: it leaves its error bound at t ≈ 0.75 s.
DIVERGING = ["--controller", "pd", "--param", "kp=0.01", "--param", "kd=0.01", "--T", "3"]


def test_a_diverged_simulate_keeps_its_result_and_says_how_to_replay_it(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", *DIVERGING, "--out", str(out)]) == 1
    text = capsys.readouterr().out
    assert sorted(p.name for p in out.iterdir()) == ["pd.npz", "pd_metrics.json"]
    assert f"replay: hoctl play {out / 'pd.npz'}" in text
    assert "** run DIVERGED **" in text and "the metrics below cover t <= 0.75 s" in text
    assert "late window t >= 0.375 s (half of the 0.75 s simulated" in text
    from hoctl.sim.result import SimResult

    r = SimResult.load(out / "pd.npz")
    assert r.diverged and abs(r.diverged_at - 0.75) < 0.01 and r.message.startswith("diverged")
    metrics = json.loads((out / "pd_metrics.json").read_text())
    assert metrics["diverged"] is True


def test_a_divergence_message_never_prints_two_equal_numbers(capsys):
    assert main(["simulate", *DIVERGING, "--json"]) == 1
    msg = json.loads(capsys.readouterr().out)["message"]
    e, bound = msg.split("|e| = ")[1].split(" rad > ")
    assert float(e) > float(bound.split()[0]), msg  # 1.092 > 1.09, not "1.09 > 1.09"


def test_a_diverged_compare_keeps_every_result_and_marks_the_row(tmp_path, capsys):
    scenario = tmp_path / "s.toml"
    scenario.write_text('T = 3\ncontrollers = ["pd", "smc"]\n[params.pd]\nkp = 0.01\nkd = 0.01\n')
    out = tmp_path / "cmp"
    code = main(["compare", "--scenario", str(scenario), "--out", str(out), "--no-playback"])
    captured = capsys.readouterr()
    assert code == 1
    assert (out / "results" / "pd.npz").is_file() and (out / "results" / "smc.npz").is_file()
    assert "pd diverged (diverged at t = 0.75 s" in captured.err
    assert f"replay: hoctl play {out / 'results' / 'pd.npz'}" in captured.err
    table = (out / "metrics.md").read_text()
    assert "| pd **(diverged at t = 0.75 s)** |" in table and "| smc |" in table


def test_a_result_survives_a_later_failure_of_its_command(tmp_path):
    """Only derived files are removed when a command stops on an error; a result is kept."""
    from hoctl import _io
    from hoctl.paper import paper_scenario

    _io.forget_created()
    result = paper_scenario(T=0.05).run("pd")
    kept = result.save(tmp_path / "new" / "r.npz")
    derived = _io.write_text(tmp_path / "new" / "derived.txt", "x")
    _io.remove_created()
    assert kept.is_file() and not derived.exists()


def test_knowledge_refuses_what_its_mode_does_not_know():
    """In the paper's mode a controller knows M(q) only: gravity and the bias raise instead of
    returning zeros a "PD + gravity" would silently add; the other modes give the model's."""
    import numpy as np
    import pytest

    from hoctl import UnknownModelError, load_robot
    from hoctl.controllers import Knowledge

    arm = load_robot("three_joint_arm")
    q, dq = np.array([0.3, -0.2, 0.5]), np.array([0.1, 0.2, -0.3])
    paper = Knowledge.paper(arm)
    with pytest.raises(UnknownModelError, match=r"'paper' uncertainty mode.*--uncertainty nominal"):
        paper.gravity(q)
    with pytest.raises(UnknownModelError, match="C q̇ \\+ G"):
        paper.bias(q, dq)
    np.testing.assert_array_equal(paper.holding_torque(q, dq), np.zeros(3))  # no friction here
    exact = Knowledge.exact(arm)
    np.testing.assert_allclose(exact.gravity(q), arm.gravity(q), rtol=0, atol=1e-12)
    np.testing.assert_allclose(exact.bias(q, dq), arm.nonlinear_effects(q, dq), atol=1e-12)
    assert np.abs(exact.gravity(q)).max() > 1.0  # a real gravity torque [N·m], not zeros
    nominal = Knowledge.nominal(arm)
    assert np.abs(nominal.gravity(q) - arm.gravity(q)).max() > 1e-3  # the nominal model's own


def test_a_gravity_compensating_controller_fails_loudly_in_the_paper_mode():
    from hoctl.controllers import Controller
    from hoctl.paper import paper_scenario

    class PG(Controller):
        """P + known gravity."""

        name = "pg-test"

        def compute(self, t, q, dq, ref):
            return -400.0 * (q - ref.q) - 40.0 * (dq - ref.dq) + self.knowledge.gravity(q)

    paper = paper_scenario(T=0.5)
    with pytest.raises(Exception, match="unknown in the 'paper' uncertainty mode"):
        paper.run(PG(paper.load_robot()))

    class P(PG):
        """P alone."""

        name = "p-test"

        def compute(self, t, q, dq, ref):
            return -400.0 * (q - ref.q) - 40.0 * (dq - ref.dq)

    nominal = paper_scenario(T=1.0, uncertainty="nominal")
    arm = nominal.load_robot()
    held = nominal.run(PG(arm, uncertainty="nominal"), arm)
    alone = nominal.run(P(arm, uncertainty="nominal"), arm)
    late = held.t >= 0.5
    e_held, e_alone = (np.abs(r.e[late]).max() for r in (held, alone))
    assert e_held < 0.5 * e_alone, (e_held, e_alone)  # the known gravity was really added


@pytest.fixture(scope="module")
def small_problem():
    from hoctl.paper import paper_scenario
    from hoctl.tuning import TuningProblem

    return TuningProblem(scenario=paper_scenario(T=0.3), late_start=0.1)


def test_extending_a_run_whose_schedules_ignore_the_horizon_equals_the_longer_run(
    small_problem, tmp_path
):
    from hoctl.optim import IPSOOptions
    from hoctl.tuning import tune

    opts = IPSOOptions(inertia="aiwf")  # no t/T anywhere: the horizon changes nothing
    kw = {"n_particles": 4, "seed": 3, "options": opts}
    ckpt = tmp_path / "c.npz"
    tune(small_problem, max_iter=3, checkpoint=ckpt, **kw)
    extended = tune(small_problem, max_iter=6, checkpoint=ckpt, resume=True, **kw)
    straight = tune(small_problem, max_iter=6, **kw)
    np.testing.assert_array_equal(extended.best_x, straight.best_x)
    assert extended.history == straight.history and extended.nit == 6
    assert extended.evaluations == straight.evaluations  # nothing scored twice
    assert extended.horizons == [[0, 3], [3, 6]] and straight.horizons == [[0, 6]]


def test_an_extension_is_reproducible_and_survives_an_interrupt(small_problem, tmp_path):
    from hoctl.tuning import load_checkpoint, tune

    kw = {"n_particles": 4, "seed": 5}

    def extend(folder, interrupt_at=None):
        ckpt = folder / "c.npz"
        folder.mkdir()
        tune(small_problem, max_iter=2, checkpoint=ckpt, **kw)
        if interrupt_at is not None:

            def stop(nit, best):
                if nit == interrupt_at:
                    raise KeyboardInterrupt

            with pytest.raises(KeyboardInterrupt):
                tune(small_problem, max_iter=5, checkpoint=ckpt, resume=True, callback=stop, **kw)
            state, meta = load_checkpoint(ckpt)
            assert state.nit == interrupt_at and meta["horizons"] == [[0, 2], [2, 5]]
        return tune(small_problem, max_iter=5, checkpoint=ckpt, resume=True, **kw)

    a, b = extend(tmp_path / "a"), extend(tmp_path / "b", interrupt_at=3)
    np.testing.assert_array_equal(a.best_x, b.best_x)
    assert a.history == b.history and a.horizons == b.horizons == [[0, 2], [2, 5]]
    assert a.nit == 5 and a.best_fitness <= a.history[2]


def test_tune_resume_names_what_differs_and_refuses_fewer_iterations(tmp_path, capsys):
    base = ["tune", "--particles", "4", "--horizon", "0.3", "--no-progress", "--out",
            str(tmp_path / "t")]  # fmt: skip
    assert main([*base, "--iters", "2"]) == 0
    capsys.readouterr()
    assert main([*base, "--iters", "3", "--resume", "--particles", "5"]) == 2
    err = capsys.readouterr().err.strip()
    assert "(--particles 4 there, 5 here)" in err and "left untouched" in err
    assert "{" not in err and "is saved in" not in err  # no dicts, no contradicting hint
    assert main([*base, "--iters", "1", "--resume"]) == 2
    assert "has done 2 iterations; --iters must be at least 2" in capsys.readouterr().err
    assert main([*base, "--iters", "3", "--resume"]) == 0
    data = json.loads((tmp_path / "t" / "hosmc-nn-ipso.json").read_text())
    assert data["nit"] == 3 and data["horizons"] == [[0, 2], [2, 3]]


# ---------------------------------------------------------------- units per joint type
SCARA = str(__import__("pathlib").Path(__file__).parent / "data" / "scara" / "scara_rrpr.urdf")


def test_a_prismatic_joint_gets_metres_and_newtons_in_simulate(capsys):
    assert main(["simulate", "--robot", SCARA, "--controller", "pd", "--T", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["joint_types"] == ["revolute", "revolute", "prismatic", "revolute"]
    assert out["joint_units"]["rmse"] == ["rad", "rad", "m", "rad"]
    assert out["joint_units"]["tv_rate_late"] == ["N·m/s", "N·m/s", "N/s", "N·m/s"]
    assert out["joint_units"]["effort"][2] == "N²·s" and out["units"]["rmse"] == "rad | m"
    assert main(["simulate", "--robot", SCARA, "--controller", "pd", "--T", "1"]) == 0
    table = capsys.readouterr().out
    row = next(line for line in table.splitlines() if line.startswith("rmse "))
    assert row.split()[2::2] == ["rad", "rad", "m", "rad"]  # each cell carries its unit
    assert "[rad]" not in row


def test_compare_tables_split_revolute_and_prismatic_joints(tmp_path):
    out = tmp_path / "c"
    code = main(["compare", "--robot", SCARA, "--controllers", "pd", "hosmc", "--T", "1",
                 "--out", str(out), "--no-playback"])  # fmt: skip
    assert code == 0
    md = (out / "metrics.md").read_text()
    assert "| rmse [rad] | rmse [m] |" in md and "tv_rate_late [N/s]" in md
    assert "the prismatic joints (quill) in m" in md
    csv_rows = (out / "metrics.csv").read_text().splitlines()
    assert csv_rows[1].startswith("pd,rmse,rad;rad;m;rad,")
    units = json.loads((out / "metrics.json").read_text())["units"]
    assert units["max_error_late"] == ["rad", "rad", "m", "rad"] and units["ee_rmse"] == "m"


def test_plots_label_a_prismatic_joint_in_metres():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hoctl.scenario import Scenario
    from hoctl.viz import plots

    sc = Scenario.for_robot(SCARA, T=0.3)
    r = sc.run("pd")
    fig, _ = plots.plot_results([r], "error", log=False, zoom=False)
    labels = [a.get_ylabel() for a in fig.axes if a.get_ylabel()]
    assert labels[2].endswith("e = q − q_d [m]") and labels[0].endswith("[rad]")
    plt.close(fig)
    fig, _ = plots.plot_results([r], "torque")
    assert [a.get_ylabel() for a in fig.axes if a.get_ylabel()][2].endswith("τ [N]")
    plt.close(fig)
    fig, _ = plots.plot_results([r], "error", log=True)
    assert next(a.get_ylabel() for a in fig.axes if a.get_ylabel()).endswith("|q − q_d| [rad]")
    plt.close(fig)


def test_sampled_initial_errors_are_scaled_per_joint_type_and_stay_inside_the_limits():
    from hoctl import load_robot
    from hoctl.robustness.outcomes import PRISMATIC_PER_RAD, initial_error_for

    arm = load_robot(SCARA)
    lo, hi = arm.position_limits
    qd0 = np.array([0.0, 0.0, -0.01, 2.95])  # the quill 1 cm from its top, the wrist near its
    e = initial_error_for(arm, qd0, 0.15)
    np.testing.assert_allclose(np.abs(e[:2]), 0.15)
    assert e[2] == pytest.approx(-0.15 * PRISMATIC_PER_RAD)  # flipped: +3 cm would leave [-0.2, 0]
    assert e[3] == pytest.approx(-0.15)  # flipped: 3.1 rad would leave [-3, 3]
    assert np.all(qd0 + e >= lo) and np.all(qd0 + e <= hi)
    tight = initial_error_for(arm, np.array([0.0, 0.0, -0.1, 0.0]), 1.0)  # 0.2 m fits neither way
    assert -0.2 < -0.1 + tight[2] < 0.0


def test_a_robustness_study_of_a_prismatic_arm_reports_metres_and_no_warning(tmp_path):
    import warnings

    from hoctl.robustness import study
    from hoctl.scenario import Scenario

    sc = Scenario.for_robot(SCARA, T=1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = study(sc, n=3, controllers=["hosmc", "pd"], seed=1)
    row = res.outcomes["hosmc"][0]
    assert {"max_error_late_m", "peak_force", "rmse_m"} <= set(row)
    from hoctl.robustness import run_sample

    r = run_sample(sc, "pd", res.samples[0])  # the quill starts mm, not 0.03–0.15 "rad", away
    e0 = r.q[0] - r.q_ref[0]
    assert 0.03 * 0.2 - 1e-9 <= abs(e0[2]) <= 0.15 * 0.2 + 1e-9
    assert abs(e0[0]) == pytest.approx(res.samples[0]["initial_error"])
    report = res.report()
    assert "0.002 m on a prismatic joint" in report and "median late max [m]" in report
    assert "no joint friction (the model has none)" in report
    assert "nan" not in report


def test_video_export_names_everything_it_lacks_at_once(monkeypatch, tmp_path, capsys):
    import sys

    from hoctl.viz.meshcat import video

    monkeypatch.setitem(sys.modules, "selenium", None)
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
    monkeypatch.setenv("HOCTL_CHROMIUM", str(tmp_path / "none"))
    monkeypatch.setenv("HOCTL_CHROMEDRIVER", str(tmp_path / "none"))
    with pytest.raises(Exception) as exc:
        video.check_prerequisites("mp4")
    msg = str(exc.value)
    for what in ("selenium", "imageio-ffmpeg", "pip install 'hoctl[video]'", "Chromium and "
                 "chromedriver", "apt-get install chromium chromium-driver"):  # fmt: skip
        assert what in msg, (what, msg)
    assert "pillow" not in msg  # installed here: not asked for
    assert main(["simulate", "--T", "0.1", "--out", str(tmp_path / "r")]) == 0
    capsys.readouterr()
    out = tmp_path / "v.gif"
    assert main(["play", str(tmp_path / "r" / "hosmc-nna.npz"), "--gif", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "selenium" in err[0] and "Chromium" in err[0] and not out.exists()


def test_a_tool_path_comparison_leads_with_the_tool_error_and_names_figures_by_quantity(
    tmp_path, capsys
):
    out = tmp_path / "c"
    code = main(["compare", "--robot", "ur5", "--reference", "circle", "--T", "1.5",
                 "--controllers", "computed-torque", "--out", str(out), "--no-playback"])  # fmt: skip
    assert code == 0
    printed = capsys.readouterr().out
    head = next(line for line in printed.splitlines() if line.startswith("| controller"))
    assert head.startswith("| controller | tool rmse [mm] | tool late max [mm] |"), head
    row = next(line for line in printed.splitlines() if line.startswith("| computed-torque"))
    metrics = json.loads((out / "metrics.json").read_text())["metrics"]["computed-torque"]
    assert row.split("|")[2].strip() == f"{metrics['ee_rmse'] * 1e3:.4g}"  # in mm
    names = sorted(p.name for p in out.glob("*.png"))
    assert names == ["joint_errors.png", "joint_positions.png", "joint_torques.png",
                     "joint_velocities.png", "tool_error.png", "tool_path.png"]  # fmt: skip


def test_compare_takes_controller_parameters_and_refuses_bad_ones_before_running(tmp_path, capsys):
    out = tmp_path / "c"
    args = ["compare", "--T", "0.5", "--controllers", "pd", "smc", "--no-playback", "--json"]
    assert main([*args, "--param", "pd.kp=10", "--param", "smc.epsilon=3",
                 "--out", str(out)]) == 0  # fmt: skip
    with_params = json.loads(capsys.readouterr().out)["metrics"]
    assert main([*args, "--out", str(tmp_path / "d")]) == 0
    default = json.loads(capsys.readouterr().out)["metrics"]
    assert with_params["pd"]["rmse"] != default["pd"]["rmse"]
    from hoctl.sim.result import SimResult

    assert SimResult.load(out / "results" / "smc.npz").meta["params"]["epsilon"] == 3
    for bad, says in (("foo.x=1", "names no controller"), ("smcx=1", "needs NAME.KEY=VALUE"),
                      ("smc.nope=1", "unknown parameter(s) ['nope']")):  # fmt: skip
        assert main([*args, "--param", bad, "--out", str(tmp_path / "e")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and says in err[0], err  # no "simulating" line before it
        assert not (tmp_path / "e").exists()


def test_position_zooms_show_the_transient_and_torque_zooms_the_late_window():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hoctl.paper import paper_scenario
    from hoctl.viz import plots

    r = paper_scenario(T=4.0).run("smc")
    for kind, xlim, title in (("position", (0.0, 1.0), "t ≤ 1 s"),
                              ("velocity", (0.0, 1.0), "t ≤ 1 s"),
                              ("torque", (2.0, 4.0), "t ≥ 2 s")):  # fmt: skip
        fig, _ = plots.plot_results([r], kind)
        side = [a for a in fig.axes if a.get_title() == title]
        assert side, (kind, [a.get_title() for a in fig.axes])
        assert side[0].get_xlim() == pytest.approx(xlim), kind
        plt.close(fig)


def test_a_robustness_report_says_which_controllers_run_at_their_effort_limit():
    from hoctl.paper import robustness_scenario
    from hoctl.robustness import study

    res = study(robustness_scenario().replace(T=1.0), n=3, controllers=["smc", "hosmc-nna"], seed=0)
    summ = res.summary()
    for c in ("smc", "hosmc-nna"):
        hit = sum(r["saturated"] > 0 for r in res.outcomes[c])
        assert summ[c]["saturated_plants"] == hit
    report = res.report()
    assert "| at the effort limit |" in report
    limited = [c for c in ("smc", "hosmc-nna") if summ[c]["saturated_plants"]]
    assert limited, "the robustness scenario drives these laws to their limits"
    for c in limited:
        assert f"{c} reaches its effort limit on {summ[c]['saturated_plants']} of 3" in report


def test_home_keeps_every_joint_inside_its_limits(tmp_path):
    from hoctl.scenario import load_scenario

    path = tmp_path / "s.toml"
    path.write_text(f'T = 1\nuncertainty = "exact"\ndesign = true\n[robot]\nname = "{SCARA}"\n'
                    '[reference]\namplitude = 0.01\n[initial]\nerror = 0.0\n')  # fmt: skip
    sc = load_scenario(path)
    arm = sc.load_robot()
    home = sc.home(arm)
    np.testing.assert_array_equal(home, [0.0, 0.0, -0.1, 0.0])  # the quill's top stop is 0
    r = sc.run("computed-torque", arm)
    assert not r.limits_violated and not r.diverged
    zero = load_scenario(path).replace(
        reference=sc.reference.__class__(offset="zero", amplitude=0.01)
    )
    assert zero.home(arm)[2] == 0.0  # "zero" is taken as given


def test_a_scenario_file_can_let_a_reference_leave_the_limits(tmp_path):
    from hoctl.errors import HoctlError
    from hoctl.scenario import load_scenario

    text = 'T = 2\n[reference]\noffset = "zero"\namplitude = 3.0\n'  # beyond joint 2's ±1.57
    (tmp_path / "a.toml").write_text(text)
    (tmp_path / "b.toml").write_text("check_limits = false\n" + text)
    with pytest.raises(HoctlError, match="limit"):
        load_scenario(tmp_path / "a.toml").run("pd")
    r = load_scenario(tmp_path / "b.toml").run("pd")  # runs, and says it left them
    assert r.limits_violated or r.diverged


def test_pd_is_not_drawn_pure_black_in_3d():
    from hoctl.viz.colors import assign_colors, parse_color, shaded

    black = parse_color(assign_colors(["pd", "smc"])[0])
    assert black == (0.0, 0.0, 0.0)  # the plots' PD
    assert shaded(black) == pytest.approx((0.3, 0.3, 0.3))  # its arm: a lit dark grey
    orange = parse_color("orange")
    assert shaded(orange) == orange


def test_a_chattering_torque_is_drawn_translucent_under_the_others():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hoctl.paper import paper_scenario
    from hoctl.viz import plots

    sc = paper_scenario(T=3.0)
    runs = [sc.run("smc"), sc.run("hosmc-nna")]
    fig, axes = plots.plot_results(runs, "torque", labels=["smc", "hosmc-nna"])
    lines = {ln.get_label(): ln for ln in axes[0].get_lines()}
    assert lines["smc"].get_alpha() == pytest.approx(0.45) and lines["smc"].get_zorder() == 1
    assert lines["hosmc-nna"].get_alpha() is None and lines["hosmc-nna"].get_zorder() > 1
    plt.close(fig)


def test_a_study_on_worker_processes_says_its_progress_job_by_job():
    from hoctl.paper import paper_scenario
    from hoctl.robustness import study

    said = []
    study(paper_scenario(T=0.3), n=2, controllers=["smc", "pd"], seed=0, backend="process",
          workers=2, progress=said.append)  # fmt: skip
    jobs = [m for m in said if m.endswith(" jobs")]
    assert jobs[-1] == f"{len(jobs)}/{len(jobs)} jobs" and len(jobs) >= 2, said


def test_design_gives_units_and_a_column_for_values_of_every_joint(capsys):
    assert main(["design", "--robot", SCARA, "--controller", "hosmc-nna", "--T", "2"]) == 0
    lines = capsys.readouterr().out.splitlines()
    head = next(line for line in lines if line.startswith("bound "))
    assert head.split()[:2] == ["bound", "unit"]
    unknown = next(line for line in lines if line.startswith("unknown "))
    assert "rad/s² | m/s²" in unknown
    params = next(line for line in lines if line.startswith("parameter "))
    assert "every joint" in params
    k1 = next(line for line in lines if line.startswith("k1 "))
    col = params.index("every joint")
    assert k1[col:].split()[0] == "0.5"  # under "every joint", not under the first joint


def test_the_default_tool_circle_on_a_scara_is_drawn_where_the_arm_reaches():
    from hoctl.errors import HoctlWarning
    from hoctl.scenario import Scenario
    from hoctl.scenario.cartesian import CircleSection

    sc = Scenario.for_robot(SCARA, T=5.0, reference=CircleSection(), uncertainty="exact")
    arm = sc.load_robot()
    with pytest.warns(HoctlWarning, match="drawn on the side facing the base"):
        ref = sc.build_reference(arm)
    r = sc.run("computed-torque", arm, reference=ref)
    assert not r.diverged and not r.limits_violated, r.message
    p = np.array([arm.frame_position(q, None) for q in r.q_ref[::25]])[:, :2]
    diameter = max(np.linalg.norm(p - x, axis=1).max() for x in p)
    assert diameter == pytest.approx(0.2, abs=0.005)  # a whole 10 cm circle [m]
    assert np.linalg.norm(p, axis=1).max() < 0.45  # inside the SCARA's reach, 0.25 + 0.2 m
    # a circle given in full is the user's: no other side is tried
    given = sc.replace(reference=CircleSection(centre=[0.6, 0.0, 0.19]))
    with pytest.raises(Exception, match="reachable workspace"):
        given.build_reference(arm)


def test_an_initial_error_that_would_start_beyond_a_limit_starts_on_the_other_side():
    from hoctl.scenario import Scenario
    from hoctl.scenario.references import SinusoidSection

    sc = Scenario.for_robot(SCARA, T=0.5).replace(
        reference=SinusoidSection(offset=[0.0, 0.0, -0.005, 0.0], amplitude=0.0),
        initial_error=[0.09, 0.09, 0.018, 0.09],
    )
    arm = sc.load_robot()
    q0, _ = sc.initial_state(arm, sc.build_reference(arm))
    np.testing.assert_allclose(q0, [0.09, 0.09, -0.023, 0.09])  # the quill: -0.005 − 0.018

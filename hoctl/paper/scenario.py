"""The paper's simulation scenario (§7) and its four controllers."""

from __future__ import annotations

from hoctl.scenario import Scenario

__all__ = ["PAPER_CONTROLLERS", "PAPER_SMC_EPSILON", "paper_scenario"]

#: The paper's four controllers, in its order.
PAPER_CONTROLLERS = ("smc", "hosmc-nna", "hosmc-nn-pso", "hosmc-nn-ipso")

#: SMC switching gain of the paper scenario [rad/s²]. In the paper's uncertainty mode the SMC knows
#: M(q) but not f = −M⁻¹(C q̇ + G), so ε must dominate sup |f + d| along the scenario, which is
#: 4.09 rad/s² on joint 2 of the paper's arm (0.077 and 0.53 on joints 1 and 3): 1.2 × 4.09 → 5.
PAPER_SMC_EPSILON = 5.0


def paper_scenario(**changes) -> Scenario:
    """The paper's scenario (§7): the 3-joint arm, ``q_d = 0.1 sin t``, ``x(0) = (0.09, 0)``,
    ``τ_d = 0.5 sin t``, M known and f unknown, 10 s at 1 kHz, the four controllers of the paper,
    a frictionless plant (the paper's model has no joint friction).

    ``changes`` are :class:`~hoctl.scenario.Scenario` fields. The SMC's ε is sized to the unknown
    f of the paper's arm (:data:`PAPER_SMC_EPSILON`), so it is set only while the scenario stays
    on that arm in the paper's uncertainty mode (and ``controller_params`` is not given): on
    another arm, or with a model known to the controller, the SMC keeps its defaults.
    """
    scenario = Scenario(controllers=PAPER_CONTROLLERS, name="paper", friction="none").replace(
        **changes
    )
    on_paper_arm = scenario.robot == "three_joint_arm" and scenario.uncertainty == "paper"
    if "controller_params" not in changes and on_paper_arm:
        scenario = scenario.replace(controller_params={"smc": {"epsilon": PAPER_SMC_EPSILON}})
    return scenario


#: Encoder resolution of :func:`robustness_scenario` [counts per revolution] (16 bits).
ROBUSTNESS_ENCODER = 65536
#: Joint friction of :func:`robustness_scenario`: damping [N·m·s/rad], Coulomb [N·m].
ROBUSTNESS_FRICTION = (0.1, 0.2)


def robustness_scenario(**changes) -> Scenario:
    """The paper's robustness claim as a scenario: the paper's arm and four controllers, 5 s,
    with what the paper's plant leaves out — joint friction (:data:`ROBUSTNESS_FRICTION`, smooth
    law), which its controllers do not know (``friction_compensation="off"``: the paper's model
    has none), and 16-bit encoders (:data:`ROBUSTNESS_ENCODER`) — for a study over plants whose
    masses, payload, disturbance, friction and rotor inertias vary (``hoctl robustness --scenario
    scenarios/robustness.toml``; the verdict in ``hoctl reproduce``)."""
    from hoctl.sim import Friction, Sensor

    b, fc = ROBUSTNESS_FRICTION
    base = paper_scenario(
        T=5.0, name="paper-robustness", friction=Friction(damping=b, coulomb=fc),
        friction_compensation="off", sensor=Sensor.encoder(ROBUSTNESS_ENCODER),
    )  # fmt: skip
    return base.replace(**changes) if changes else base

"""Property-based tests (hypothesis) over the valid parameter ranges, on real FMU outputs through FMI.

- The controller FMU never returns NaN for finite inputs: after every doStep its outputs are finite
  (a step it refuses, because the law diverged, leaves the last good outputs in place and stops the
  instance; examples refused at their first step do not count).
- The plant's energy balance: with the disturbance off, the true arm M = M0 / (1 - model_error)
  (likewise C, G) conserves E = (1/2 dq^T M0 dq + P0(q)) / (1 - model_error) up to the work of the
  torque. The torque is held over each communication step, so its work over [t_k, t_k+1] is exactly
  tau_k . (q_k+1 - q_k): the balance W = E(T) - E(0) is then exact for the continuous model, and
  only RK4's error remains.
"""
from __future__ import annotations

import math

import pytest
from fmpy.fmi1 import FMICallException
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from armcosim.robot_model.closed_form import ArmParameters, kinetic_energy, potential_energy

from helpers import SingleFmu

#: derandomize: the examples follow from the test's source alone (the same in every run and in CI).
FMU_SETTINGS = settings(max_examples=25, deadline=None, derandomize=True, database=None,
                        suppress_health_check=[HealthCheck.function_scoped_fixture])
CONTROLLER_OUTPUTS = [f"{n}[{i}]" for n in ("tau", "e", "s", "d_hat", "k1_hat", "k3_hat", "b3_hat", "s_a") for i in (1, 2)]
CONTROLLER_INPUTS = [f"{n}[{i}]" for n in ("q", "dq", "q_ref", "dq_ref", "ddq_ref") for i in (1, 2)]


def _between(low: float, high: float) -> st.SearchStrategy[float]:
    return st.floats(min_value=low, max_value=high, allow_nan=False, allow_infinity=False)


@st.composite
def controller_parameters(draw) -> dict:
    """Every controller parameter inside its allowed range (gains over four decades), l1 > l2."""
    l2 = draw(_between(1.01, 1.99))
    gains = {name: draw(_between(0.01, 100.0)) for name in ("m1", "m2", "k1_hat0", "k2", "k3_hat0", "k4",
                                                              "eta1", "eta2", "b1", "b2", "v")}
    return {**gains, "variant": draw(st.integers(1, 4)), "a": draw(_between(0.001, 0.999)), "l2": l2,
            "l1": draw(_between(l2 + 0.01, 3.0)), "h1": draw(_between(1.01, 3.0)), "h2": draw(_between(0.01, 0.99)),
            "b3_hat0": draw(_between(0.0, 10.0)), "equivalent_form": draw(st.integers(1, 2)),
            "de_floor": draw(_between(1e-6, 1.0)), "fo_memory_length": draw(st.integers(0, 200))}


#: Finite inputs, zero included (sig(0) and |de|^(l2-1) at 0 are the delicate points), up to 1000.
finite_inputs = st.lists(st.lists(st.one_of(st.just(0.0), _between(-1e3, 1e3)), min_size=10, max_size=10),
                         min_size=1, max_size=8)


@FMU_SETTINGS
@given(parameters=controller_parameters(), samples=finite_inputs)
def test_controller_never_returns_nan_for_finite_inputs(fmu_dir, parameters, samples):
    with SingleFmu(fmu_dir / "FoNftsmController.fmu", parameters) as controller:
        last_good, accepted = controller.get(*CONTROLLER_OUTPUTS), 0
        for k, sample in enumerate(samples):
            controller.set_values(dict(zip(CONTROLLER_INPUTS, sample)))
            try:
                controller.step(k * 1e-3, 1e-3)
            except FMICallException:
                # A refusal (the law diverged past the FMU's limit) leaves the last good outputs in
                # place, and the instance refuses every later step.
                assert controller.get(*CONTROLLER_OUTPUTS) == last_good
                with pytest.raises(FMICallException):
                    controller.step((k + 1) * 1e-3, 1e-3)
                break
            outputs = controller.get(*CONTROLLER_OUTPUTS)
            assert all(math.isfinite(v) for v in outputs), dict(zip(CONTROLLER_OUTPUTS, outputs))
            last_good, accepted = outputs, accepted + 1
    # An example whose first step is refused checks nothing about NaN: it does not count, and if
    # every example were refused hypothesis would fail the test as unsatisfiable.
    assume(accepted > 0)


@st.composite
def arms(draw) -> dict:
    """A physical nominal arm (p1 p2 > p3^2, so M0 is positive definite) and its model error."""
    p1, p2 = draw(_between(0.5, 5.0)), draw(_between(0.1, 2.0))
    return {"p1": p1, "p2": p2, "p3": draw(_between(-0.9, 0.9)) * math.sqrt(p1 * p2),
            "p4": draw(_between(0.0, 5.0)), "p5": draw(_between(0.0, 5.0)), "g": draw(_between(0.0, 20.0)),
            "model_error": draw(_between(0.0, 0.5))}


H = 2e-3
torques = st.lists(st.tuples(_between(-30.0, 30.0), _between(-30.0, 30.0)), min_size=5, max_size=50)


@FMU_SETTINGS
@given(arm=arms(), torque_sequence=torques, q0=st.tuples(_between(-3.0, 3.0), _between(-3.0, 3.0)),
       dq0=st.tuples(_between(-2.0, 2.0), _between(-2.0, 2.0)))
def test_plant_energy_balance_holds_for_random_torques(fmu_dir, arm, torque_sequence, q0, dq0):
    parameters = {**arm, "q0[1]": q0[0], "q0[2]": q0[1], "dq0[1]": dq0[0], "dq0[2]": dq0[1], "substeps": 4,
                  **{f"disturbance_{kind}[{i}]": 0.0 for kind in ("offset", "amplitude") for i in (1, 2)}}
    nominal = ArmParameters(**{name: arm[name] for name in ("p1", "p2", "p3", "p4", "p5", "g")})

    def energy(q, dq) -> float:
        return (kinetic_energy(nominal, q, dq) + potential_energy(nominal, q)) / (1.0 - arm["model_error"])

    with SingleFmu(fmu_dir / "TwoLinkArm.fmu", parameters) as plant:
        q, dq = plant.get("q[1]", "q[2]"), plant.get("dq[1]", "dq[2]")
        start, work, scale = energy(q, dq), 0.0, 0.0
        for k, tau in enumerate(torque_sequence):
            plant.set(**{"tau[1]": tau[0], "tau[2]": tau[1]})
            plant.step(k * H, H)
            q_next = plant.get("q[1]", "q[2]")
            work += tau[0] * (q_next[0] - q[0]) + tau[1] * (q_next[1] - q[1])    # exact for a held torque
            q, dq = q_next, plant.get("dq[1]", "dq[2]")
            scale = max(scale, abs(energy(q, dq)), abs(work))
        change = energy(q, dq) - start
    # RK4 with h/4 = 0.5 ms sub-steps: its energy error is O(h^4) in the motion's time scales. Over
    # 550 random examples of these ranges the worst was 7.5e-8 of the energies involved, so 1e-6
    # leaves a margin of ten. Leaving out the 1 / (1 - model_error) of the true model misses by up to
    # 16 % in the same examples; leaving out gravity or one joint's work by far more.
    assert abs(change - work) <= 1e-6 * max(1.0, abs(start), scale), (change, work)

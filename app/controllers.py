"""Which control law a loop runs: the registry behind ``SimulationConfig(controller=NAME)``.

Every name of ``app.choices.CONTROLLER_NAMES`` maps to a
:class:`ControllerSpec`: a one-line summary, what the law cannot render
(``controller.control_law.Limitation``) and how it is built from the loop's
nominal model, shared limits (``VdcGains``) and admittance. ``build_controller``
builds one and logs its limitations; ``controller_for`` builds one for a
running ``Simulation`` and starts it from the loop's current state, so that a
loop can change law between two ticks.

How each baseline's gains were chosen: docs/controllers.md.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

from controller.admittance import AdmittanceParameters
from controller.control_law import ControlLaw, Limitation
from controller.gains import VdcGains
from controller.hierarchical import AdmittanceVdcController
from controller.model import ArmModel
from controller.operational_space_impedance import (OPERATIONAL_SPACE_LIMITATIONS,
                                                    OperationalSpaceImpedance)
from controller.position_admittance import POSITION_ADMITTANCE_LIMITATIONS, PositionAdmittance
from controller.torque_feedback_impedance import (TORQUE_FEEDBACK_LIMITATIONS,
                                                  TorqueFeedbackImpedance)
from controller.validation import choice

from app.choices import CONTROLLER_NAMES

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ControllerSpec:
    """One selectable law.

    Attributes:
        name: its name in ``app.choices.CONTROLLER_NAMES``.
        summary: one line: what it is and where it comes from.
        limitations: the admittance terms it does not render, and why.
        build: ``build(arm, gains, admittance) -> ControlLaw``.
        envelope_applies: the measured envelopes (``app.envelope_assets``)
            were swept with this law; False: it runs without one.
    """

    name: str
    summary: str
    limitations: tuple[Limitation, ...]
    build: Callable[[ArmModel, VdcGains, AdmittanceParameters], ControlLaw]
    envelope_applies: bool = False


def _vdc(flexible: bool):
    def build(arm, gains, admittance):
        return AdmittanceVdcController(arm, gains, admittance, flexible=flexible)
    return build


_VDC_RIGID_LIMITATIONS = (
    Limitation("K_d", "the joint springs are left out of the motor command (the link-side "
                      "required torque goes to the motor), so the tool lags and rings where "
                      "the springs deflect"),
)

CONTROLLERS: dict[str, ControllerSpec] = {
    "vdc": ControllerSpec(
        "vdc", "the paper's VDC with its flexible-joint layer (eqs. 24-41, admittance 18-23)",
        (), _vdc(True), envelope_applies=True),
    "vdc_rigid": ControllerSpec(
        "vdc_rigid", "the same VDC without the flexible-joint layer (eqs. 38-41 with phi = q)",
        _VDC_RIGID_LIMITATIONS, _vdc(False)),
    "torque_feedback_impedance": ControllerSpec(
        "torque_feedback_impedance",
        "passivity-based impedance with joint-torque feedback on the static-equivalent motor "
        "position (Albu-Schaeffer, Ott, Hirzinger 2007; Ott et al. 2008)",
        TORQUE_FEEDBACK_LIMITATIONS, TorqueFeedbackImpedance),
    "position_admittance": ControllerSpec(
        "position_admittance",
        "virtual mass-spring-damper from the wrench -> reference pose -> damped least-squares "
        "IK -> motor-side joint PID + gravity (ros2_controllers' admittance_controller)",
        POSITION_ADMITTANCE_LIMITATIONS, PositionAdmittance),
    "operational_space_impedance": ControllerSpec(
        "operational_space_impedance",
        "rigid Cartesian impedance J^T(K e + D de) + C dq + g + null space (Khatib, Hogan; "
        "Franka's example, mjctrl) sent to the motors",
        OPERATIONAL_SPACE_LIMITATIONS, OperationalSpaceImpedance),
}


def controller_spec(name: str) -> ControllerSpec:
    """The spec of ``name``; ``InvalidParameter`` listing the names for any other."""
    choice(name, "controller", CONTROLLER_NAMES)
    if name not in CONTROLLERS:  # a name of CONTROLLER_NAMES not built yet
        choice(name, "controller (built)", tuple(CONTROLLERS))
    return CONTROLLERS[name]


def shared_gains(name: str, gains: VdcGains) -> VdcGains:
    """``gains`` as law ``name`` uses them: a law the envelopes were not
    measured with runs without one (``ControllerSpec.envelope_applies``)."""
    if controller_spec(name).envelope_applies or gains.limits.envelope is None:
        return gains
    return gains.replace(limits=gains.limits.replace(envelope=None))


def build_controller(name: str, arm: ArmModel, gains: VdcGains,
                     admittance: AdmittanceParameters) -> ControlLaw:
    """Law ``name`` on ``arm`` with ``gains`` (``shared_gains``) and ``admittance``;
    logs (INFO) what it cannot render. Every law runs any arm: its per-joint
    settings follow the arm's ``gains`` (``VdcGains.for_robot``; the rule of
    each baseline: docs/controllers.md).
    """
    spec = controller_spec(name)
    law = spec.build(arm, shared_gains(name, gains), admittance)
    log.info("controller %s: %s", name, spec.summary)
    for limitation in spec.limitations:
        log.info("controller %s does not render %s", name, limitation)
    return law


def controller_for(sim, name: str) -> ControlLaw:
    """Law ``name`` for the running ``app.simulation.Simulation`` ``sim``:
    its model, shared limits and current admittance, started from its last
    measurement with the desired point ``sim.x_d`` (the caller swaps it in
    between ticks). Changes nothing in ``sim``."""
    law = build_controller(name, sim.arm, sim.gains, sim.admittance)
    meas = sim.meas
    law.reset(meas.q, meas.dq, meas.phi, meas.dphi, x_d=sim.x_d)
    return law


__all__ = ["CONTROLLERS", "ControllerSpec", "build_controller", "controller_for",
           "controller_spec", "shared_gains"]

"""What the two motors draw and deliver: electrical energy, copper losses, mechanical work.

MuJoCo's ``dcmotor`` gives the motor-side torque ``tau_m = Kt i`` as ``actuator_force`` and the
motor-side speed ``omega_m = gear omega`` as ``actuator_velocity`` (the force range is the
drive's current limit, so the current is ``i = tau_m / Kt`` whether or not it is clipped). Per
motor and step dt:

    P_elec = i (i R + Ke omega_m) = i^2 R + tau_m omega_m    (electrical power into the motor)
    P_cu   = i^2 R                                           (copper loss)
    P_mech = tau_m omega_m                                   (mechanical power at the shaft = at the joint)

``electrical_energy_j`` counts only power drawn from the supply (the drive does not regenerate:
negative P_elec is dissipated, not returned); ``net_electrical_energy_j`` is the plain integral.
``positive_work_j`` integrates only the positive mechanical power, as the brachiation
literature's cost of transport does. The cost of transport is E / (m g d) for a distance d.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from brachiation_mj.checks import check_positive


@dataclass
class EnergyTotals:
    """Energies (J) integrated since the meter was made or reset."""

    electrical_energy_j: float = 0.0
    net_electrical_energy_j: float = 0.0
    copper_loss_j: float = 0.0
    positive_work_j: float = 0.0
    net_work_j: float = 0.0

    def to_dict(self) -> dict[str, float]:
        """The totals as a dict of field name to energy (J)."""
        return dict(self.__dict__)


class EnergyMeter:
    """Integrates the dcmotors' powers step by step (call :meth:`update` after each ``mj_step``)."""

    def __init__(self, model: mujoco.MjModel, actuators: tuple[str, ...] | None = None) -> None:
        if actuators is None:
            ids = [i for i in range(model.nu) if model.actuator_gaintype[i] == mujoco.mjtGain.mjGAIN_DCMOTOR]
        else:
            ids = [model.actuator(name).id for name in actuators]
        if not ids:
            raise ValueError("the model has no dcmotor actuators to meter")
        self.ids = np.array(ids)
        self.resistance = model.actuator_gainprm[self.ids, 0].copy()
        self.kt = model.actuator_gainprm[self.ids, 1].copy()
        self._motors = tuple(zip(self.ids.tolist(), self.kt.tolist(), self.resistance.tolist()))
        self.totals = EnergyTotals()

    def reset(self) -> None:
        """Start the totals again from zero."""
        self.totals = EnergyTotals()

    def powers(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(P_elec, P_cu, P_mech) per metered motor (W) at ``data``'s state."""
        tau = data.actuator_force[self.ids]
        omega = data.actuator_velocity[self.ids]
        i = tau / self.kt
        p_cu = i * i * self.resistance
        p_mech = tau * omega
        return p_cu + p_mech, p_cu, p_mech

    def update(self, data: mujoco.MjData, dt: float) -> None:
        """Add one step of length ``dt`` (s) at the powers of ``data``."""
        if not 0.0 < dt < math.inf:  # the check in a comparison: this runs at every physics step
            dt = check_positive("dt", dt)
        # the powers of :meth:`powers` in Python floats (two motors: numpy's per-call overhead
        # would dominate a ladder traversal's step)
        force, velocity = data.actuator_force, data.actuator_velocity
        el = el_pos = cu = mech = mech_pos = 0.0
        for i, kt, r in self._motors:
            tau = float(force[i])
            cur = tau / kt
            p_cu = cur * cur * r
            p_mech = tau * float(velocity[i])
            p_el = p_cu + p_mech
            el += p_el
            el_pos += max(p_el, 0.0)
            cu += p_cu
            mech += p_mech
            mech_pos += max(p_mech, 0.0)
        t = self.totals
        t.electrical_energy_j += el_pos * dt
        t.net_electrical_energy_j += el * dt
        t.copper_loss_j += cu * dt
        t.positive_work_j += mech_pos * dt
        t.net_work_j += mech * dt


def cost_of_transport(energy_j: float, mass_kg: float, distance_m: float, g: float = 9.81) -> float:
    """Dimensionless cost of transport E / (m g d)."""
    return float(energy_j) / (
        check_positive("mass_kg", mass_kg) * check_positive("g", g) * check_positive("distance_m", distance_m)
    )

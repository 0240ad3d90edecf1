"""Candidate loop changes and gain probes for a soak window (``studies.stop_window``).

Each factory returns a window change: a function of the loop, applied at the window's start,
that changes the controller's arrays in place (the tick's kernels read them every tick).
"""

from __future__ import annotations


#: Singularity-robust damping candidates (eq. 35's variable damping, Nakamura / Chiaverini):
#: name -> (threshold on ``s_min``, largest damping) [-], from the window's start.
ROBUST_DAMPING = {"sr0.12_0.05": (0.12, 0.05), "sr0.12_0.1": (0.12, 0.1),
                  "sr0.2_0.1": (0.2, 0.1), "sr0.25_0.15": (0.25, 0.15)}
#: Gain probes (what rings): name -> (gain, factor); ``K_B``/``K_O`` are the link and object
#: velocity feedback (eq. 29, 34), ``k_vphi`` the motor-side velocity gain (eq. 38).
GAIN_PROBES = {"kb_half": ("K", 0.5), "kb_double": ("K", 2.0),
               "kvphi_half": ("k_vphi", 0.5), "kvphi_double": ("k_vphi", 2.0)}
#: Probes of eq. 19's acceleration feedback ``Lambda_b (xd_ddot - x_ddot)``: the measured
#: tool acceleration's low-pass (section 5.1, ``task_acceleration_cutoff_hz``, 5 Hz) at
#: this cut-off instead [Hz], the same order.
ACCELERATION_CUTOFFS = {f"acc_lp{c:g}": c for c in (2.5, 3.5, 4.0, 10.0)}


def robust_damping(threshold: float, damping: float):
    """A window change: eq. 35's damping from ``s_min`` < ``threshold`` on, up to ``damping`` [-]."""
    def change(loop) -> None:
        ctrl = loop.sim.controller
        ctrl._thr2, ctrl._max_damping2 = threshold ** 2, damping ** 2  # passed every tick
    return change


def gain_probe(gain: str, factor: float):
    """A window change: ``gain`` (``GAIN_PROBES``) times ``factor`` [-]."""
    def change(loop) -> None:
        ctrl = loop.sim.controller
        if gain == "K":
            ctrl.K_B *= factor  # bound in place in the chain's kernel
            ctrl.K_O *= factor
        else:
            ctrl.joints.k_vphi *= factor  # a view of the joints' settings table
    return change


def acceleration_cutoff(cutoff_hz: float):
    """A window change: the measured tool acceleration low-passed at ``cutoff_hz`` [Hz]."""
    def change(loop) -> None:
        from controller.filters import ButterworthLowPass, LowPassParameters

        ctrl = loop.sim.controller
        old = ctrl._acc_filter.params
        b, a, _ = ButterworthLowPass(LowPassParameters(cutoff_hz=cutoff_hz,
                                                       sample_rate_hz=old.sample_rate_hz,
                                                       order=old.order), 6).compiled_state()
        ctrl._acc_sos[0][:], ctrl._acc_sos[1][:] = b, a  # read in place by the tick's kernel
    return change


__all__ = ["ACCELERATION_CUTOFFS", "GAIN_PROBES", "ROBUST_DAMPING", "acceleration_cutoff",
           "gain_probe", "robust_damping"]

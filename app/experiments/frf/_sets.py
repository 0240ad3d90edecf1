"""The FRF's admittance sets: each admittance to measure and the multisine RMS that drives it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controller.admittance import AdmittanceParameters


@dataclass(frozen=True)
class AdmittanceSet:
    """One admittance to measure, and the multisine RMS per axis that drives it [N]."""

    name: str
    note: str
    M_d: tuple[float, float, float]
    D_d: tuple[float, float, float]
    K_d: tuple[float, float, float]
    force_rms: tuple[float, float, float]

    def admittance(self, scale: float = 1.0) -> AdmittanceParameters:
        """M_d, D_d, K_d, all times ``scale`` (``HELD_SCALE`` for the held condition)."""
        return AdmittanceParameters(M_d=np.multiply(self.M_d, scale), D_d=np.multiply(self.D_d, scale),
                                    K_d=np.multiply(self.K_d, scale))


#: Across the realizable range (``assets/envelope.json`` and
#: ``assets/envelope_compensated.json``: the light set's K_d/D_d of 5 1/s at
#: D_d = 50 N s/m limit-cycled against the 20 kN/m surface, 2 1/s is stable;
#: its M_d/D_d of 0.05 s is the smallest the compensated rendering's sweep measured).
#: The force RMS moves the tool by a few mm where the set is soft and a few
#: tenths of a mm where it is stiff, and keeps the peak force under ~60 N.
ADMITTANCE_SETS = {
    s.name: s for s in (
        AdmittanceSet("table1", "Table 1, free drag (K_d = 0)",
                      (25.0, 25.0, 12.5), (250.0, 250.0, 125.0), (0.0, 0.0, 0.0), (3.0, 3.0, 2.0)),
        AdmittanceSet("section53", "section 5.3: stiff in x-y, compliant in z",
                      (200.0, 200.0, 40.0), (1000.0, 1000.0, 200.0), (15000.0, 15000.0, 1200.0),
                      (15.0, 15.0, 3.0)),
        AdmittanceSet("stiff", "stiff: Lambda_a = 40 1/s, Lambda_b = 0.1 s",
                      (40.0, 40.0, 40.0), (400.0, 400.0, 400.0), (16000.0, 16000.0, 16000.0),
                      (15.0, 15.0, 10.0)),
        AdmittanceSet("light", "light: D_d = 50 N s/m, Lambda_b = 0.05 s, Lambda_a = 2 1/s",
                      (2.5, 2.5, 2.5), (50.0, 50.0, 50.0), (100.0, 100.0, 100.0), (1.5, 1.5, 1.5)),
    )
}

#: Sets run only when named (``--sets``): a set that suits another arm than the
#: Gen3 (``assets/presets.json``; the arm's description lists the preset).
MORE_SETS = {
    s.name: s for s in (
        AdmittanceSet("section53_lb01", "section 5.3 at Lambda_b = 0.1 s: half its M_d, the FR3's "
                      "preset", (100.0, 100.0, 20.0), (1000.0, 1000.0, 200.0),
                      (15000.0, 15000.0, 1200.0), (15.0, 15.0, 3.0)),
        # The stiff set at the largest K_d/D_d (20 1/s) the FR3's and the UR5's coarse maps
        # swept: the stiff set's 40 1/s is outside them, so refused there.
        AdmittanceSet("stiff_la20", "stiff at Lambda_a = 20 1/s (half its K_d), Lambda_b = 0.1 s: "
                      "inside the coarse arm maps", (40.0, 40.0, 40.0), (400.0, 400.0, 400.0),
                      (8000.0, 8000.0, 8000.0), (15.0, 15.0, 10.0)),
    )
}
#: Every set ``run`` knows by name.
KNOWN_SETS = {**ADMITTANCE_SETS, **MORE_SETS}

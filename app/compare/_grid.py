"""What a comparison runs: the protocols' settings, and one Ray task per run.

``CompareGrid`` holds every protocol's size; ``GRIDS`` names four of them:
``tiny`` (seconds of simulated time, for tests: its FRF a 2 s multisine), ``quick`` (about 2 simulated
minutes per controller: one FRF set, 5-6 s runs, a 3-node envelope at half
speed; for a shared, loaded machine), ``docs`` (the docs page's intended
size: about 20-30 min on 2 idle cores for five controllers) and ``full`` (the
experiments' own lengths and more seeds). ``items`` lists every run of
every protocol on every controller, each a JSON-ready dict with a key that
names all it depends on, so a resumed comparison never mixes two sizes.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from controller.errors import InvalidParameter
from controller.robot import DEFAULT_ROBOT

from app.experiments.frf import PERIOD
from app.sweep.grid import EnvelopeGrid

#: The protocols, in the order their runs are submitted within a tier
#: (``items``: cheap ones first, so an interrupted comparison has them for
#: every controller).
PROTOCOLS = ("bench", "push", "tracking", "contact", "envelope", "frf")


@dataclass(frozen=True)
class CompareGrid:
    """Sizes of every protocol of ``vdc-lab compare``.

    Attributes:
        seeds: robots (``model_error.seed`` and sensor-noise seed) of the
            push, tracking, contact and bench runs.
        push_s: length of each push run [s]; the push starts at ``push_start_s``.
        push_start_s: when the push starts [s].
        push_settled_s: the statics are averaged from here to the end [s].
        tracking_s: length of the free-space tracking run [s].
        tracking_from_s: the error is taken from here to the end [s].
        contact_s: length of the section 5.3 contact run [s], per force source.
        contact_time_scale: its path's time scale [-] (1: the paper's 10 s period).
        frf_sets: admittance sets of ``app.experiments.frf.ADMITTANCE_SETS``.
        frf_conditions: "free", "contact" or both.
        frf_sources: force sources of the FRF runs.
        frf_periods: multisine periods per FRF run (the first dropped), >= 3.
        frf_period_s: the multisine's period T_p [s]
            (``app.experiments.frf.check_period``): lines 1 / T_p .. 5 Hz.
        frf_seeds: seeds of the FRF runs (excitation phases and robot).
        envelope: the reduced stability-envelope grid on z (its own seeds).
        bench_ticks: ticks of each tick-cost measurement.
    """

    seeds: tuple[int, ...] = (0, 1)
    push_s: float = 16.0
    push_start_s: float = 1.0
    push_settled_s: float = 6.0
    tracking_s: float = 20.0
    tracking_from_s: float = 10.0
    contact_s: float = 60.0
    contact_time_scale: float = 1.0
    frf_sets: tuple[str, ...] = ("table1", "section53", "stiff", "light")
    frf_conditions: tuple[str, ...] = ("free", "contact")
    frf_sources: tuple[str, ...] = ("observer", "truth")
    frf_periods: int = 3
    frf_period_s: float = PERIOD
    frf_seeds: tuple[int, ...] = (0,)
    envelope: EnvelopeGrid = field(default_factory=lambda: EnvelopeGrid(
        D_d=(50.0, 200.0, 800.0), Lambda_b=(0.05, 0.2), Lambda_a=(2.0, 6.0, 20.0),
        stiffness=(0.0, 5e3, 2e4), seeds=(0,)))
    bench_ticks: int = 2000

    def __post_init__(self) -> None:
        from app.choices import FORCE_SOURCES
        from app.experiments.frf import ADMITTANCE_SETS, CONDITIONS, check_period

        for name, values, options in (("frf_sets", self.frf_sets, tuple(ADMITTANCE_SETS)),
                                      ("frf_conditions", self.frf_conditions, CONDITIONS),
                                      ("frf_sources", self.frf_sources, FORCE_SOURCES)):
            bad = [v for v in values if v not in options]
            if bad or not values:
                raise InvalidParameter(f"{name} must be a non-empty subset of {options}, got {values!r}")
        for name in ("seeds", "frf_seeds"):
            seeds = getattr(self, name)
            if not seeds or len(set(seeds)) != len(seeds) or any(int(s) != s or s < 0 for s in seeds):
                raise InvalidParameter(f"{name} must be distinct whole numbers >= 0, got {seeds!r}")
        if self.envelope.axis != "z":
            raise InvalidParameter(f"the comparison's envelope is on z, got {self.envelope.axis!r}")
        if not (isinstance(self.frf_periods, int) and self.frf_periods >= 3):
            raise InvalidParameter(f"frf_periods must be an integer >= 3, got {self.frf_periods!r}")
        check_period(self.frf_period_s)

    def to_dict(self) -> dict:
        out = dataclasses.asdict(self)
        out["envelope"] = self.envelope.to_dict()
        return out


GRIDS = {
    "tiny": CompareGrid(
        seeds=(0, 1), push_s=1.5, push_start_s=0.4, push_settled_s=1.0, tracking_s=1.5,
        tracking_from_s=0.5, contact_s=3.0, contact_time_scale=0.3, frf_sets=("section53",),
        frf_conditions=("free",), frf_sources=("truth",), frf_period_s=2.0,
        envelope=EnvelopeGrid(D_d=(200.0,), Lambda_b=(0.2,), Lambda_a=(6.0,), stiffness=(0.0, 5e3),
                              seeds=(0,), time_scale=0.3),
        bench_ticks=200),
    "quick": CompareGrid(
        push_s=6.0, push_start_s=1.0, push_settled_s=2.5, tracking_s=6.0, tracking_from_s=3.0,
        contact_s=5.0, frf_sets=("section53",), frf_conditions=("free", "contact"),
        frf_sources=("observer",),
        envelope=EnvelopeGrid(D_d=(50.0, 200.0, 800.0), Lambda_b=(0.2,), Lambda_a=(6.0,),
                              stiffness=(0.0, 5e3), seeds=(0,), time_scale=0.5),
        bench_ticks=1000),
    "docs": CompareGrid(),
    "full": CompareGrid(
        seeds=(0, 1, 2, 3, 4), push_s=30.0, push_start_s=2.0, push_settled_s=10.0,
        frf_sources=("observer", "sensor", "truth"), frf_seeds=(0, 1, 2),
        envelope=EnvelopeGrid(seeds=(0, 1)), bench_ticks=3000),
}


def grid_named(name: str) -> CompareGrid:
    """``GRIDS[name]``, or an error listing the names."""
    if name not in GRIDS:
        raise InvalidParameter(f"grid must be one of {', '.join(GRIDS)}, got {name!r}")
    return GRIDS[name]


def _key(item: dict) -> str:
    rest = (f"{k}={item[k]}" for k in sorted(item) if k not in ("protocol", "out", "spec"))
    return "|".join([item["protocol"], *rest])


def _tier(item: dict, grid: CompareGrid) -> int:
    """0 for the runs of every protocol's first seed (the first FRF condition), 1 for
    the next, ...: an interrupted comparison has every protocol on every controller."""
    if item["protocol"] == "envelope":
        return 0
    if item["protocol"] == "frf":
        return (grid.frf_seeds.index(item["seed"]) * len(grid.frf_conditions)
                + grid.frf_conditions.index(item["condition"]))
    return grid.seeds.index(item["seed"])


def items(grid: CompareGrid, controllers, out: str,
          robot: str = DEFAULT_ROBOT) -> tuple[list[dict], list[str]]:
    """Every run (the task's argument) and its key, by tier (``_tier``), then protocols
    in ``PROTOCOLS`` order, controllers interleaved within each, on arm ``robot``
    (named in each item and key but the Gen3's, whose keys stay as they were)."""
    runs: list[dict] = []
    arm = {} if robot == DEFAULT_ROBOT else {"robot": robot}
    for protocol in PROTOCOLS:
        for c in controllers:
            runs += [dict(item, protocol=protocol, controller=c, **arm)
                     for item in _protocol_items(protocol, grid, robot)]
    # stable: controllers stay interleaved
    runs.sort(key=lambda it: (_tier(it, grid), PROTOCOLS.index(it["protocol"])))
    for it in runs:
        if it["protocol"] == "contact":
            it["out"] = out
    return runs, [_key(it) for it in runs]


def _protocol_items(protocol: str, g: CompareGrid, robot: str = DEFAULT_ROBOT) -> list[dict]:
    if protocol == "bench":
        return [{"seed": s, "ticks": g.bench_ticks} for s in g.seeds]
    if protocol == "push":
        return [{"seed": s, "axis": a, "seconds": g.push_s, "start_s": g.push_start_s,
                 "settled_s": g.push_settled_s} for s in g.seeds for a in range(3)]
    if protocol == "tracking":
        return [{"seed": s, "seconds": g.tracking_s, "from_s": g.tracking_from_s} for s in g.seeds]
    if protocol == "contact":
        return [{"seed": s, "seconds": g.contact_s, "time_scale": g.contact_time_scale}
                for s in g.seeds]
    if protocol == "envelope":
        specs = [dataclasses.replace(spec, robot=robot) for spec in g.envelope.specs()]
        return [{"run": spec.key, "spec": dataclasses.asdict(spec)} for spec in specs]
    # The default period is not named, so a comparison's keys stay as they were.
    period = {} if g.frf_period_s == PERIOD else {"period_s": g.frf_period_s}
    return [{"seed": s, "set": st, "condition": c, "source": src, "periods": g.frf_periods,
             **period}
            for s in g.frf_seeds for st in g.frf_sets for c in g.frf_conditions for src in g.frf_sources]

"""The ``vdc-lab`` command.

    vdc-lab                       start the dashboard (same as ``vdc-lab serve``)
    vdc-lab serve [--host H] [--port P] [--token T] [--recordings DIR] [--foxglove [PORT]]
    vdc-lab experiment {estimation,drag,contact,frf,estimation6,all,report} --out DIR [--seed N]
                       [--duration S (contact)] [--periods N] [--period S] (frf)
    vdc-lab identify [--out FILE] [--seed N]
    vdc-lab bench [--json FILE]
    vdc-lab bench --browser [--seconds S] [--json FILE]   (source checkout: benchmarks/)
    vdc-lab bench --foxglove [--seconds S] [--json FILE]  (source checkout: benchmarks/)
    vdc-lab soak --minutes N
    vdc-lab replay LOG [--host H] [--port P] [--token T] [--recordings DIR]
                                  watch a log.npz or a recording in the browser
    vdc-lab export LOG --mcap OUT [--every N]     convert a log to MCAP (Foxglove)
    vdc-lab push --axis fz --shape step --amplitude 10 --duration 2 [--mdk M,D,K] [--csv F] [--png F]
    vdc-lab sweep envelope --out DIR | montecarlo EXPERIMENT --seeds N | throughput
    vdc-lab study KIND --out DIR [--only A,B] [--seed N]  (source checkout: studies/)
    vdc-lab compare --out DIR [--controllers A,B] [--grid tiny|docs|full] [--address ADDR]
    vdc-lab info                  print the simulated robot's parameters

``--robot NAME`` (gen3, fr3, ur5) picks the arm: ``serve``, ``soak``, ``info``,
``compare``, ``sweep envelope`` and ``experiment drag/contact/frf`` run any arm; the other commands that take it
refuse all but the Gen3 (``app.robot_option``).
Serving options given before the command are the command's own, or refused
when it has none of that name (``app.cli_options``).
"""

from ._main import main
from ._parser import build_parser

__all__ = ["build_parser", "main"]

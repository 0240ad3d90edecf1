"""The callgrind driver of the instruction counts (``benchmarks.plant_instructions``,
``benchmarks.tick_instructions``).

The parent runs the benchmark's own module again as a child under
``valgrind --tool=callgrind`` with instrumentation off (imports and warm-up
run at a fraction of callgrind's cost). The child warms up, prints ``warm``
and waits (``wait_for_go``); the parent switches instrumentation on with
``callgrind_control -i on`` and lets it go. Collection is toggled on around
one ``functools.reduce`` over the counted work, so only that is counted.
``callgrind_annotate --inclusive=yes`` then gives the program's total and
each symbol's inclusive count.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

#: The tools the parent needs (``apt-get install valgrind``).
TOOLS = ("valgrind", "callgrind_annotate", "callgrind_control")


def missing_tools() -> str | None:
    """What to install, or None when every tool of ``TOOLS`` is on the PATH."""
    if all(shutil.which(t) for t in TOOLS):
        return None
    return f"needs {', '.join(TOOLS)}: apt-get install valgrind"


def wait_for_go(go: str, say: str = "warm") -> None:
    """In the child, after its warm-up: say so and wait for the parent's file ``go``."""
    print(say, flush=True)
    while not os.path.exists(go):
        time.sleep(0.05)


def _counted_child(module: str, child_args: list[str], out: str, go: str) -> subprocess.Popen:
    """``python -m module --child *child_args --go GO`` under callgrind, instrumentation
    and collection off until switched on (only inside ``functools.reduce``)."""
    return subprocess.Popen(
        ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", "--instr-atstart=no",
         "--collect-atstart=no", "--toggle-collect=functools_reduce", sys.executable, "-m",
         module, "--child", *child_args, "--go", go],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)


def annotate_each(module: str, child_args: list[str], parts: int) -> list[str]:
    """``callgrind_annotate``'s listing of each of ``parts`` counted parts of one child.

    The child (``python -m module --child *child_args --go GO``) does, for part k:
    its warm-up, ``wait_for_go(f"{GO}.{k}")``, the counted ``functools.reduce``, then
    ``wait_for_go(f"{GO}.{k}.dumped", say="done")``. The parent switches instrumentation
    on for the counted part only and dumps callgrind's counts after each, so one
    valgrind start-up serves every part.
    """
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "callgrind.out")
        go = os.path.join(tmp, "go")
        child = _counted_child(module, child_args, out, go)

        def control(*options: str) -> None:
            subprocess.run(["callgrind_control", *options, str(child.pid)], check=True,
                           capture_output=True)

        for k in range(parts):
            if child.stdout.readline().strip() != "warm":
                child.kill()
                raise RuntimeError(f"the counted child did not finish warm-up {k}")
            control("-i", "on")
            open(f"{go}.{k}", "w").close()
            if child.stdout.readline().strip() != "done":
                child.kill()
                raise RuntimeError(f"the counted child did not finish part {k}")
            control(f"--dump=part{k}")
            control("-i", "off")
            open(f"{go}.{k}.dumped", "w").close()
        if child.wait() != 0:
            raise RuntimeError(f"the counted child failed (exit code {child.returncode})")
        dumps = sorted((f for f in os.listdir(tmp) if f.startswith("callgrind.out.")),
                       key=lambda f: int(f.rsplit(".", 1)[1]))
        if len(dumps) != parts:
            raise RuntimeError(f"expected {parts} callgrind dumps, found {dumps}")
        return [subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100",
                                os.path.join(tmp, f)], check=True, capture_output=True,
                               text=True).stdout for f in dumps]


def annotate(module: str, child_args: list[str], keep: str | None = None) -> str:
    """``callgrind_annotate``'s inclusive listing of ``python -m module --child
    *child_args --go FILE`` counted under callgrind (module docstring).

    ``keep``: also copy callgrind's profile there (for ``callgrind_annotate``).
    """
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "callgrind.out")
        go = os.path.join(tmp, "go")
        child = _counted_child(module, child_args, out, go)
        if child.stdout.readline().strip() != "warm":
            child.kill()
            raise RuntimeError("the counted child did not finish its warm-up")
        subprocess.run(["callgrind_control", "-i", "on", str(child.pid)], check=True,
                       capture_output=True)
        open(go, "w").close()
        if child.wait() != 0:
            raise RuntimeError(f"the counted child failed (exit code {child.returncode})")
        annotated = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100",
                                    out], check=True, capture_output=True, text=True).stdout
        if keep:
            shutil.copyfile(out, keep)
    return annotated


def program_total(annotated: str) -> int:
    """The counted instructions in all (``PROGRAM TOTALS``)."""
    return int(re.search(r"^\s*([\d,]+).*PROGRAM TOTALS", annotated, re.M).group(1).replace(",", ""))


def inclusive(annotated: str, symbol: str) -> int | None:
    """``symbol``'s inclusive count, or None where it does not appear."""
    found = re.search(rf"^\s*([\d,]+)\s.*\b{symbol}\b", annotated, re.M)
    return int(found.group(1).replace(",", "")) if found else None

"""A misbehaving FMI 3.0 plant FMU for the early-return rule's tests (docs/spec.md §7): the
installed ``FrictionOscillator-fmi3.fmu``'s own shipped sources (its ``sources/`` and
``buildDescription.xml``) compiled as they are, their ``fmi3DoStep`` renamed in its object file
(objcopy) and wrapped by ``tests/fmu/faulty_step.c``, which reports from a given communication
point on an early return with a lastSuccessfulTime that a trusting master would take as the new
time. Every other fmi3 function is the plant's own; the FMU's model identifier is
``FaultyOscillator``. The fault is a compile definition of this test build only: the product FMU
is untouched. Import as ``from faulty_fmu import build_faulty_fmu`` (``tests/`` is on the
path)."""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import zipfile
from pathlib import Path
from xml.etree import ElementTree as etree

import fmpy
from unstick.fmi.installed import fmu_path

#: The faults of faulty_step.c (FAULT_KIND), by name.
FAULTS: dict[str, int] = {
    "at-start": 1,  # early return at t, no eventHandlingNeeded, no step
    "spin": 2,  # early return at t with eventHandlingNeeded, at every call
    "beyond": 3,  # the plant's step, then lastSuccessfulTime = t + 2h
    "nan": 4,  # ... lastSuccessfulTime = NaN
    "backwards": 5,  # ... lastSuccessfulTime = t - h
    "inf": 6,  # ... lastSuccessfulTime = +inf
    "event-at-start": 7,  # early return at t with eventHandlingNeeded once per point: accepted
    # the event rule (FAULT_KIND 8-13 of faulty_step.c)
    "no-settle": 8,  # fmi3UpdateDiscreteStates: discreteStatesNeedUpdate at every call
    "settles-late": 9,  # ... at the first EVENT_ITERATION_LIMIT - 1 calls: accepted
    "terminate": 10,  # fmi3DoStep: terminateSimulation
    "terminate-in-update": 11,  # fmi3UpdateDiscreteStates: terminateSimulation
    "time-event": 12,  # fmi3UpdateDiscreteStates: nextEventTimeDefined, nextEventTime = t + 1
    "event-at-end": 13,  # a full return with eventHandlingNeeded: accepted
}
#: The functions of the plant that faulty_step.c wraps (renamed unstick_plant_<name>).
WRAPPED = (
    "fmi3DoStep",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterEventMode",
    "fmi3EnterStepMode",
    "fmi3EnterInitializationMode",
)
#: The masters' bound on fmi3UpdateDiscreteStates calls in one Event Mode (docs/spec.md §7),
#: as the spec states it: "settles-late" settles at the last call the rule allows.
EVENT_ITERATION_LIMIT = 10
MODEL_IDENTIFIER = "FaultyOscillator"
SHIM = Path(__file__).resolve().parent / "fmu" / "faulty_step.c"
FMI_HEADERS = Path(fmpy.__file__).parent / "c-code"
PLATFORM = "x86_64-linux"
#: The sanitizers of c_controller/tools/run-sanitized-tests, for the plant built under it.
SANITIZE = ["-fsanitize=address,undefined", "-fno-omit-frame-pointer"]


def _tool(name: str) -> str:
    found = shutil.which(name)
    assert found, f"{name} is required to build the faulty test FMU (.ci/run installs it)"
    return found


def _run(cmd: list[str]) -> None:
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    assert proc.returncode == 0, f"{' '.join(cmd)}: {proc.stderr}"


def build_faulty_fmu(fault: str, into: Path, start: float = 0.0) -> Path:
    """``into/FaultyOscillator-<fault>-from-<start>.fmu``: the plant whose fmi3DoStep from the
    communication point ``start`` on misbehaves as ``fault`` (a key of :data:`FAULTS`)."""
    gcc, objcopy, nm = _tool("gcc"), _tool("objcopy"), _tool("nm")
    real = fmu_path(3)
    work = into / f"build-{fault}-{start!r}"
    work.mkdir(parents=True)
    with zipfile.ZipFile(real) as z:
        z.extractall(work / "fmu")
    sources = work / "fmu" / "sources"
    build = etree.parse(str(sources / "buildDescription.xml")).getroot()
    names = [f.get("name") for f in build.iter("SourceFile")]
    assert names, "the installed FMU's buildDescription.xml names no source file"
    flags = ["-std=c99", "-O2", "-fPIC", f"-I{sources}", f"-I{FMI_HEADERS}"]
    if os.environ.get("UNSTICK_EXPECT_SANITIZED") == "1":  # the sanitized run: the plant too
        flags += SANITIZE
    objects = []
    for name in names:
        obj = work / (Path(name).stem + ".o")
        _run([gcc, *flags, "-c", str(sources / name), "-o", str(obj)])
        symbols = subprocess.run([nm, str(obj)], capture_output=True, text=True, check=True)
        defined = {line.split()[-1] for line in symbols.stdout.splitlines() if " T " in line}
        for name in sorted(defined.intersection(WRAPPED)):
            _run([objcopy, "--redefine-sym", f"{name}=unstick_plant_{name}", str(obj)])
        objects.append(str(obj))
    shim = work / "faulty_step.o"
    defines = [f"-DFAULT_KIND={FAULTS[fault]}", f"-DFAULT_FROM={start!r}"]
    defines.append(f"-DFAULT_SETTLE={EVENT_ITERATION_LIMIT}")
    _run([gcc, *flags, "-Wall", "-Wextra", "-Werror", *defines, "-c", str(SHIM), "-o", str(shim)])
    library = work / f"{MODEL_IDENTIFIER}.so"
    sanitize = SANITIZE if os.environ.get("UNSTICK_EXPECT_SANITIZED") == "1" else []
    _run([gcc, "-shared", *sanitize, "-o", str(library), *objects, str(shim), "-lm"])
    md = (work / "fmu" / "modelDescription.xml").read_text(encoding="utf-8")
    marker = 'modelIdentifier="FrictionOscillator"'
    assert md.count(marker) == 1, "the installed FMU's model identifier moved"
    md = md.replace(marker, f'modelIdentifier="{MODEL_IDENTIFIER}"')
    out = into / f"{MODEL_IDENTIFIER}-{fault}-from-{start!r}.fmu"
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", md)
        z.write(library, f"binaries/{PLATFORM}/{MODEL_IDENTIFIER}.so")
    return out


#: The faults the early-return rule refuses (all but the rule-abiding event at the step's start).
REFUSED = ["at-start", "spin", "beyond", "nan", "backwards", "inf"]
#: The faults the event rule refuses, and the call and output its message names.
EVENT_REFUSED = {
    "no-settle": (
        "fmi3UpdateDiscreteStates",
        "at",
        "discreteStatesNeedUpdate=true 10 times in a row",
    ),
    "terminate": ("fmi3DoStep", "from", "terminateSimulation=true"),
    "terminate-in-update": ("fmi3UpdateDiscreteStates", "at", "terminateSimulation=true"),
    "time-event": ("fmi3UpdateDiscreteStates", "at", "nextEventTimeDefined=true (nextEventTime="),
}

#: paper-spring (h = 0.01 s, from x = 2.5 slipping: x = 1 + 1.5 cos t) has no mode switch before
#: it crosses x0 = 0 at t = arccos(-2/3) = 2.30 s, so with the fault from t = 2 the first faulty
#: doStep is the 201st, from t_200 = 200 h towards t_201 = 201 h (times as the loop computes them).
SCENARIO = "paper-spring"
H = 0.01
FAULT_AT = 2.0
GRID_STEPS_BEFORE = 200
T, T_N = GRID_STEPS_BEFORE * H, (GRID_STEPS_BEFORE + 1) * H
assert T == FAULT_AT and math.acos(-2.0 / 3.0) > T_N


def faulty_last(fault: str, t: float = T, t_n: float = T_N) -> float:
    """The lastSuccessfulTime faulty_step.c reports on the step from t towards t_n (h = t_n - t)."""
    h = t_n - t
    return {
        "at-start": t,
        "spin": t,
        "beyond": t + 2.0 * h,
        "nan": math.nan,
        "backwards": t - h,
        "inf": math.inf,
    }[fault]


#: What a refusal names: the FMU, the step (from t towards t_n) and the value.
REFUSAL = re.compile(
    r"fmi3DoStep of (?P<fmu>\w+) from t=(?P<t>\S+) towards (?P<t_n>\S+) returned early with "
    r"lastSuccessfulTime=(?P<last>\S+): "
)


def assert_names_the_fault(message: str, fault: str) -> None:
    """``message`` names the faulty FMU, the first faulty step and its lastSuccessfulTime, the
    times read back exactly."""
    m = REFUSAL.search(message)
    assert m is not None, message
    assert m["fmu"] == MODEL_IDENTIFIER
    assert (float(m["t"]), float(m["t_n"])) == (T, T_N)
    last, want = float(m["last"]), faulty_last(fault)
    assert last == want or (math.isnan(last) and math.isnan(want)), message
    assert "\n" not in message


#: What the event rule's refusal names: the call, the FMU, the time, the output.
EVENT_REFUSAL = re.compile(
    r"(?P<call>fmi3\w+) of (?P<fmu>\w+) (?P<when>at|from) t=(?P<t>\S+) returned (?P<output>.+): "
    r"[^:]+ \(the event rule of docs/spec\.md\)$"
)
#: paper-spring's first event from t = 2 s on: the reversal of x = 1 + 1.5 cos t at t = pi
#: (v = -1.5 sin t = 0; an early return there, Event Mode at that time)
REVERSAL = math.pi


def assert_names_the_event_fault(message: str, fault: str) -> None:
    """``message`` is the event rule's refusal of ``fault`` (a key of :data:`EVENT_REFUSED`): the
    faulty FMU, the call and the output, at the first faulty time -- the doStep from t = 2 s
    for terminateSimulation from fmi3DoStep, else the Event Mode at the reversal (t = pi)."""
    m = EVENT_REFUSAL.search(message)
    assert m is not None, message
    call, when, output = EVENT_REFUSED[fault]
    assert (m["fmu"], m["call"], m["when"]) == (MODEL_IDENTIFIER, call, when), message
    assert m["output"].startswith(output), message
    t = float(m["t"])
    if fault == "terminate":
        assert t == T, message
    else:
        assert abs(t - REVERSAL) < 1e-9, message
    if fault == "time-event":
        assert m["output"].endswith(")"), message
        assert float(m["output"][len(output) : -1]) == t + 1.0, message
    assert "\n" not in message


__all__ = [
    "EVENT_REFUSED",
    "FAULTS",
    "GRID_STEPS_BEFORE",
    "MODEL_IDENTIFIER",
    "REFUSED",
    "REVERSAL",
    "SCENARIO",
    "T_N",
    "T",
    "assert_names_the_event_fault",
    "assert_names_the_fault",
    "build_faulty_fmu",
    "faulty_last",
]

"""FMI details that importers the project did not write found (issue 19, item 4), each against the
standard's text and the paper case's closed form (m = k = alpha = 1, x_start = 2.5: the mass
sticks at t = pi, x = -0.5; then x(tau) = -1 + cos(tau - pi/3) after the impulse sqrt(0.75)):

- N1: each FMU names its own standard's functions in its messages;
- N2: eventHandlingNeeded only at an event (FMI 3.0 §4.2.1), not at a later early-return time;
- N3: the log categories do what their descriptions say, as each standard defines loggingOn and
  fmiXSetDebugLogging;
- N7: the outputs are intermediateUpdate variables, readable in the intermediate-update callback;
- a second fmi2FreeInstance / fmi3FreeInstance of one instance is logged and survived.
"""

from __future__ import annotations

import math
import subprocess
import sys
import zipfile
from pathlib import Path
from typing import Any

import pytest
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.fmi3 import FMU3Slave
from lxml import etree
from unstick.fmi import fmu_path

ULP = 2.0**-52
OUTPUTS = ("x", "v", "stuck", "mode", "friction", "energy", "impulses_applied", "stick_events")


@pytest.fixture(scope="module")
def unzipped(tmp_path_factory: pytest.TempPathFactory) -> dict[int, Path]:
    return {
        v: Path(extract(str(fmu_path(v)), unzipdir=str(tmp_path_factory.mktemp(f"fmi{v}"))))
        for v in (2, 3)
    }


def _vrs(version: int) -> dict[str, int]:
    md = read_model_description(str(fmu_path(version)))
    return {v.name: v.valueReference for v in md.modelVariables}


class Log:
    """(status, category, message) of every logMessage / logger call."""

    def __init__(self) -> None:
        self.lines: list[tuple[int, str, str]] = []
        self.callbacks: Any = None  # the FMI 2.0 callbacks, alive as long as the instance

    def fmi3(self, env, status, category, message) -> None:  # fmpy's fmi3LogMessageCallback
        self.lines.append((status, category.decode(), message.decode()))

    def fmi2(self, env, name, status, category, message) -> None:  # fmpy's fmi2 logger
        self.lines.append((status, category.decode(), message.decode()))

    def errors(self) -> list[str]:
        return [m for s, _c, m in self.lines if s == 3]


def _slave(unzipped: dict[int, Path], version: int) -> Any:
    md = read_model_description(str(fmu_path(version)))
    slave = FMU3Slave if version == 3 else FMU2Slave
    return slave(
        guid=md.guid,
        unzipDirectory=str(unzipped[version]),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="details",
    )


def _fmu3(unzipped: dict[int, Path], log: Log, **instantiate) -> FMU3Slave:
    fmu = _slave(unzipped, 3)
    fmu.instantiate(logMessage=log.fmi3, **instantiate)
    return fmu


def _fmu2(unzipped: dict[int, Path], log: Log, logging_on: bool = False) -> FMU2Slave:
    fmu = _slave(unzipped, 2)
    fmu.instantiate(loggingOn=logging_on, callbacks=_callbacks2(log))
    return fmu


def _callbacks2(log: Log) -> Any:
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(log.fmi2)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    log.callbacks = cb
    return cb


def _status(call) -> int:
    """The fmiXStatus of a call through fmpy (which raises on error)."""
    try:
        call()
    except FMICallException as exc:
        return int(exc.status)
    return 0


# ---------------------------------------------------------------------------------------------
# N1: each FMU names its own standard's functions


def test_fmi3_messages_name_fmi3_functions(unzipped) -> None:
    vr = _vrs(3)
    log = Log()
    fmu = _fmu3(unzipped, log, loggingOn=True)
    fmu.enterInitializationMode()
    assert _status(lambda: fmu.setFloat64([vr["m"]], [-1.0])) == 3
    assert _status(lambda: fmu.getFloat64([4242], 1)) == 3
    assert _status(lambda: fmu.getInt32([4242], 1)) == 3
    assert _status(lambda: fmu.getBoolean([4242], 1)) == 3
    assert _status(lambda: fmu.setInt32([vr["mode"]], [1])) == 3
    assert _status(lambda: fmu.setBoolean([vr["stuck"]], [True])) == 3
    fmu.setFloat64([vr["b"], vr["x_start"], vr["w_amplitude"]], [1e10, 2.5, 0.1])
    fmu.exitInitializationMode()
    # a step whose event search exceeds its budget (docs/performance.md, the hostile cases)
    assert _status(lambda: fmu.doStep(0.0, 1e-3)) == 3
    errors = log.errors()
    assert errors[0].startswith("fmi3SetFloat64: invalid parameter m = -1"), errors[0]
    assert errors[1].startswith("fmi3GetFloat64: unknown value reference 4242"), errors[1]
    assert errors[2].startswith("fmi3GetInt32: unknown value reference 4242"), errors[2]
    assert errors[3].startswith("fmi3GetBoolean: unknown value reference 4242"), errors[3]
    assert errors[4].startswith("fmi3SetInt32:"), errors[4]
    assert errors[5].startswith("fmi3SetBoolean:"), errors[5]
    assert errors[-1].startswith("fmi3DoStep: event search exceeded"), errors[-1]
    assert not [m for _s, _c, m in log.lines if "fmi2" in m]
    fmu.freeInstance()


def test_fmi3_initialization_messages_name_fmi3(unzipped) -> None:
    vr = _vrs(3)
    log = Log()
    fmu = _fmu3(unzipped, log, loggingOn=True)
    fmu.setFloat64([vr["k"], vr["m"]], [1e300, 1e-300])  # k/m overflows: found at exit
    fmu.enterInitializationMode()
    assert _status(fmu.exitInitializationMode) == 3
    assert log.errors()[-1].startswith("fmi3ExitInitializationMode: invalid parameters k ="), log
    fmu.freeInstance()


def test_fmi2_messages_keep_naming_fmi2(unzipped) -> None:
    vr = _vrs(2)
    log = Log()
    fmu = _fmu2(unzipped, log)
    fmu.enterInitializationMode()
    assert _status(lambda: fmu.setReal([vr["m"]], [-1.0])) == 3
    fmu.setReal([vr["k"], vr["m"]], [1e300, 1e-300])
    assert _status(fmu.exitInitializationMode) == 3
    errors = log.errors()
    assert errors[0].startswith("fmi2SetReal: invalid parameter m = -1"), errors
    assert errors[1].startswith("fmi2ExitInitializationMode: invalid parameters k ="), errors
    fmu.freeInstance()


# ---------------------------------------------------------------------------------------------
# N2 and N7: the intermediate-update callback at the stick


class Recorder:
    """An intermediate-update callback: requests an early return at t_event + later (or not),
    and reads the required intermediate outputs when the FMU allows it."""

    def __init__(self, vr: dict[str, int], later: float | None) -> None:
        self.fmu: FMU3Slave | None = None
        self.vr = vr
        self.later = later
        self.rows: list[dict[str, float]] = []
        self.get_allowed: list[bool] = []
        self.refused: list[str] = []  # variables whose get failed (fmpy raises in the callback)

    def __call__(self, env, time, set_requested, get_allowed, finished, can_return, req, when):
        self.get_allowed.append(bool(get_allowed))
        if get_allowed and self.fmu is not None:
            f = self.fmu
            row = {"time": time}
            getters = [(n, f.getFloat64) for n in ("x", "v", "friction", "energy")]
            getters += [(n, f.getInt32) for n in ("mode", "impulses_applied", "stick_events")]
            getters.append(("stuck", f.getBoolean))
            for name, get in getters:
                try:
                    (row[name],) = get([self.vr[name]], 1)
                except FMICallException:
                    self.refused.append(name)
            self.rows.append(row)
        if self.later is not None and can_return:
            req[0] = True
            when[0] = time + self.later
        else:
            req[0] = False


def _paper3(unzipped, log: Log, later: float | None, required: tuple[str, ...] = OUTPUTS):
    vr = _vrs(3)
    rec = Recorder(vr, later)
    fmu = _fmu3(
        unzipped,
        log,
        loggingOn=True,
        eventModeUsed=True,
        earlyReturnAllowed=True,
        intermediateUpdate=rec,
        requiredIntermediateVariables=[vr[n] for n in required],
    )
    rec.fmu = fmu
    fmu.enterInitializationMode(startTime=0.0)
    fmu.setFloat64([vr["x_start"]], [2.5])
    fmu.exitInitializationMode()
    fmu.updateDiscreteStates()
    fmu.enterStepMode()
    return fmu, rec, vr


def test_no_event_handling_at_a_later_early_return_time(unzipped) -> None:
    log = Log()
    fmu, _rec, _vr = _paper3(unzipped, log, later=0.25, required=())
    ehn, term, early, last = fmu.doStep(0.0, 4.0)
    # returned at pi + 0.25 as asked, where nothing happens: no Event Mode (FMI 3.0 §4.2.1)
    assert early and not term
    assert last == pytest.approx(math.pi + 0.25, abs=4 * ULP * 4)
    assert not ehn
    fmu.freeInstance()


def test_event_handling_at_the_event_itself(unzipped) -> None:
    log = Log()
    fmu, _rec, _vr = _paper3(unzipped, log, later=0.0, required=())
    ehn, _term, early, last = fmu.doStep(0.0, 4.0)
    assert early and ehn and abs(last - math.pi) <= 2 * ULP * math.pi
    fmu.freeInstance()


def test_outputs_are_intermediate_update_variables() -> None:
    with zipfile.ZipFile(fmu_path(3)) as z:
        doc = etree.fromstring(z.read("modelDescription.xml"))
    flagged = {
        v.get("name") for v in doc.find("ModelVariables") if v.get("intermediateUpdate") == "true"
    }
    outputs = {v.get("name") for v in doc.find("ModelVariables") if v.get("causality") == "output"}
    assert flagged == outputs == set(OUTPUTS)


def test_intermediate_outputs_at_the_stick_are_the_closed_form(unzipped) -> None:
    log = Log()
    fmu, rec, vr = _paper3(unzipped, log, later=None)
    fmu.doStep(0.0, 4.0)  # no early return requested: the callback only records
    assert rec.get_allowed and all(rec.get_allowed)
    (stick,) = [r for r in rec.rows if r["stuck"]]
    assert abs(stick["time"] - math.pi) <= 2 * ULP * math.pi
    assert stick["x"] == pytest.approx(-0.5, abs=4 * ULP) and stick["v"] == 0.0
    # |k x_start| = 2.5 > alpha_s = 1: slipping from the start, so this is the first stick
    assert stick["mode"] == 0 and stick["stick_events"] == 1 and stick["impulses_applied"] == 0
    # at rest at -0.5: the spring force 0.5 is balanced by static friction -0.5 (k = 1)
    assert stick["friction"] == pytest.approx(-0.5, abs=4 * ULP)
    assert stick["energy"] == pytest.approx(0.125, abs=4 * ULP)
    # after the step the outputs are those at t = 4, still stuck at the same place
    (x,) = fmu.getFloat64([vr["x"]], 1)
    assert x == stick["x"]
    assert not log.errors() and not rec.refused
    fmu.freeInstance()


def test_only_required_variables_are_readable_in_the_callback(unzipped) -> None:
    log = Log()
    fmu, rec, _vr = _paper3(unzipped, log, later=None, required=("x",))
    fmu.doStep(0.0, 4.0)
    (stick,) = rec.rows
    assert stick["x"] == pytest.approx(-0.5, abs=4 * ULP)
    assert set(rec.refused) == set(OUTPUTS) - {"x"}
    assert log.errors() and all("requiredIntermediateVariables" in m for m in log.errors())
    fmu.freeInstance()


def test_a_variable_that_is_not_intermediate_cannot_be_required(unzipped) -> None:
    log = Log()
    vr = _vrs(3)
    fmu = _slave(unzipped, 3)
    with pytest.raises(Exception, match="Failed to instantiate"):
        fmu.instantiate(
            loggingOn=True,
            logMessage=log.fmi3,
            intermediateUpdate=lambda *a: None,
            requiredIntermediateVariables=[vr["m"]],
        )
    assert log.errors() and "m" in log.errors()[0] and "intermediateUpdate" in log.errors()[0]


# ---------------------------------------------------------------------------------------------
# N3: log categories as each standard defines them


def _categories(version: int) -> dict[str, str]:
    md = read_model_description(str(fmu_path(version)))
    return {c.name: c.description or "" for c in md.logCategories}


def test_fmi3_categories_say_when_errors_are_logged() -> None:
    cats = _categories(3)
    assert "always" not in cats["logStatusError"]
    assert "loggingOn" in cats["logStatusError"]


def test_fmi3_errors_follow_the_categories(unzipped) -> None:
    vr = _vrs(3)
    # loggingOn = true: every category on; switching logEvents off leaves the errors on
    log = Log()
    fmu = _fmu3(unzipped, log, loggingOn=True)
    fmu.setDebugLogging(False, ["logEvents"])
    assert _status(lambda: fmu.setFloat64([vr["m"]], [-1.0])) == 3
    assert log.errors(), "an error was not logged with logStatusError on"
    fmu.freeInstance()
    # loggingOn = false: no call at all (FMI 3.0 §2.3.1) until the importer turns errors on
    log = Log()
    fmu = _fmu3(unzipped, log, loggingOn=False)
    assert _status(lambda: fmu.setFloat64([vr["m"]], [-1.0])) == 3
    assert log.lines == []
    fmu.setDebugLogging(True, ["logStatusError"])
    assert _status(lambda: fmu.setFloat64([vr["m"]], [-2.0])) == 3
    assert len(log.errors()) == 1 and all(c == "logStatusError" for _s, c, _m in log.lines)
    fmu.freeInstance()


def test_fmi2_errors_are_logged_without_logging_on_as_described(unzipped) -> None:
    cats = _categories(2)
    assert "loggingOn" in cats["logStatusError"]
    vr = _vrs(2)
    log = Log()
    fmu = _fmu2(unzipped, log, logging_on=False)
    assert _status(lambda: fmu.setReal([vr["m"]], [-1.0])) == 3
    assert len(log.errors()) == 1
    fmu.setDebugLogging(False, ["logStatusError"])  # the importer switches them off
    assert _status(lambda: fmu.setReal([vr["m"]], [-2.0])) == 3
    assert len(log.errors()) == 1
    fmu.freeInstance()


def test_fmi2_instantiate_says_when_the_importers_memory_runs_out(unzipped) -> None:
    # the importer's allocateMemory answers NULL: fmi2Instantiate returns NULL and says why
    log = Log()
    cb = _callbacks2(log)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(lambda n, size: None)
    fmu = _slave(unzipped, 2)
    with pytest.raises(Exception, match=r"[Ff]ailed to instantiate"):
        fmu.instantiate(callbacks=cb)
    assert log.errors() == ["fmi2Instantiate: out of memory (the instance)"], log.lines


# ---------------------------------------------------------------------------------------------
# A second FreeInstance on one instance


DOUBLE_FREE = """
import ctypes, sys
from fmpy import extract, read_model_description
from fmpy.fmi{v} import FMU{v}Slave
md = read_model_description({path!r})
fmu = FMU{v}Slave(guid=md.guid, unzipDirectory=extract({path!r}),
                 modelIdentifier="FrictionOscillator", instanceName="twice")
lines = []
def log3(env, status, category, message):
    lines.append(message.decode())
def log2(env, name, status, category, message):
    lines.append(message.decode())
if {v} == 3:
    fmu.instantiate(loggingOn=True, logMessage=log3)
else:
    from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
    from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
    from fmpy import calloc, free
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(log2)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    fmu.instantiate(callbacks=cb)
c = fmu.component
free_instance = fmu.dll.fmi{v}FreeInstance
free_instance.argtypes = [ctypes.c_void_p]
free_instance.restype = None
free_instance(c)
free_instance(c)
print("survived", len(lines))
print(lines[-1] if lines else "")
"""


@pytest.mark.parametrize("version", [2, 3])
def test_a_second_free_instance_is_logged_and_survived(version: int) -> None:
    code = DOUBLE_FREE.format(v=version, path=str(fmu_path(version)))
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr[-2000:]
    survived, message = run.stdout.splitlines()
    assert survived == "survived 1"
    assert message.startswith(f"fmi{version}FreeInstance:") and "freed" in message, message

"""A plant FMU of the user's (``--fmu FILE``, ``RunSession(fmu=...)``, the C master's ``fmu=``,
the sweep key ``fmu``) is checked before any run by one rule (unstick.fmi.foreign): a readable
archive of the run's FMI version with a Co-Simulation interface, a binary for this platform and
the installed plant's parameters, inputs and outputs by name and type. Whatever fails is one
line naming the file (exit 2 in the CLI, a UserError in the API) -- not an error of the first FMI
call. The bad FMUs are the installed one with one thing taken out."""

from __future__ import annotations

import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from unstick.cosim.cmaster import CMaster, MasterError
from unstick.cosim.session import RunSession
from unstick.errors import UserError
from unstick.fmi import fmu_path
from unstick.fmi.foreign import check_plant_fmu
from unstick.scenario import load_scenario
from unstick.sweep.parse import sweep_from_dict


def _rewrite(
    src: Path,
    dst: Path,
    *,
    drop: str | tuple[str, ...] = (),
    xml: tuple[tuple[str, str], ...] = (),
) -> Path:
    """A copy of the FMU ``src`` without the members starting with ``drop`` and with the
    substitutions ``xml`` (regular expressions, every match) in its modelDescription.xml."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            if drop and item.filename.startswith(drop):
                continue
            data = zin.read(item.filename)
            if xml and item.filename == "modelDescription.xml":
                text = data.decode("utf-8")
                for pattern, replacement in xml:
                    text, n = re.subn(pattern, replacement, text)
                    assert n >= 1 or pattern.startswith("</"), (
                        pattern
                    )  # (a closing tag may be none)
                data = text.encode("utf-8")
            zout.writestr(item, data)
    return dst


def _bad(kind: str, fmi: int, tmp: Path) -> Path:
    src = fmu_path(fmi)
    if kind == "model-exchange only":
        # the CoSimulation element made a ModelExchange one with the same model identifier
        me = (r'<CoSimulation\b[^>]*?(modelIdentifier="[^"]+")[^>]*?(/?)>', r"<ModelExchange \1\2>")
        return _rewrite(src, tmp / "me.fmu", xml=(me, (r"</CoSimulation>", "</ModelExchange>")))
    if kind == "no binary for this platform":  # (a source FMU: binaries for none)
        return _rewrite(src, tmp / "nobin.fmu", drop="binaries/")
    if kind == "a variable missing":
        return _rewrite(src, tmp / "novel.fmu", xml=((r'name="v"', 'name="velocity"'),))
    if kind == "a directory":
        (tmp / "dir.fmu").mkdir()
        return tmp / "dir.fmu"
    raise AssertionError(kind)


CASES = {
    "model-exchange only": "it has no Co-Simulation interface",
    "no binary for this platform": "no binary for this platform (binaries/",
    "a variable missing": "the plant's variables v (",
    "a directory": "not a file",
}


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("kind", sorted(CASES))
def test_a_bad_plant_fmu_is_one_line_naming_it(tmp_path: Path, kind: str, fmi: int) -> None:
    bad = _bad(kind, fmi, tmp_path)
    with pytest.raises(UserError) as err:
        RunSession(load_scenario("paper-spring"), "sil", fmi=fmi, fmu=bad)
    message = str(err.value)
    assert message.startswith(f"plant FMU '{bad}'") and CASES[kind] in message, message
    assert "\n" not in message
    # the C master, the sweep engine's, says the same
    with pytest.raises(MasterError, match=re.escape(CASES[kind])):
        CMaster(fmi, event_driven=fmi == 3, fmu=bad)
    # and a sweep file naming it is refused when it is read
    doc = {"base": "paper-spring", "fmi": fmi, "fmu": str(bad), "axes": {"x_start": [2.5]}}
    with pytest.raises(UserError, match=re.escape(CASES[kind])):
        sweep_from_dict("bad", doc, "bad.toml", tmp_path)


@pytest.mark.parametrize("kind", sorted(CASES))
def test_unstick_run_refuses_it_with_exit_2(tmp_path: Path, kind: str) -> None:
    bad = _bad(kind, 3, tmp_path)
    out = tmp_path / "out"
    exe = str(Path(sys.executable).with_name("unstick"))
    args = ["run", "paper-spring", "--fmi", "3", "--fmu", str(bad), "--out", str(out), "--no-plot"]
    proc = subprocess.run(
        [exe, *args],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    lines = proc.stderr.splitlines()
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    assert lines[0].startswith("unstick: error: plant FMU ") and CASES[kind] in lines[0], lines
    assert not out.exists() or not any(out.iterdir())


def test_the_installed_plant_passes_the_check(tmp_path: Path) -> None:
    # the rule refuses none of the product's own FMUs, copied elsewhere
    for fmi in (2, 3):
        copy = _rewrite(fmu_path(fmi), tmp_path / f"copy{fmi}.fmu")
        session = RunSession(load_scenario("paper-spring"), "sil", fmi=fmi, fmu=copy)
        assert session.fmu == copy.resolve()


@pytest.mark.parametrize("fmi", [2, 3])
def test_the_check_looks_where_the_loops_load_the_binary(
    tmp_path: Path, fmi: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """On Linux/aarch64 fmpy names FMI 2.0's folder linux64 (system + pointer width: x86-64's);
    the loops load binaries/aarch64-linux there (docs/spec.md §4 "Platforms"), and so does the
    check. Here fmpy's platform is set to aarch64's and the FMU keeps one binary folder."""
    with zipfile.ZipFile(fmu_path(fmi)) as z:
        folders = {n.split("/")[1] for n in z.namelist() if n.startswith("binaries/")}
    assert "aarch64-linux" in folders  # CI builds every platform (UNSTICK_FMU_PLATFORMS=all)
    x86 = "linux64" if fmi == 2 else "x86_64-linux"
    only_arm = _rewrite(fmu_path(fmi), tmp_path / "arm.fmu", drop=_other(folders, "aarch64-linux"))
    only_x86 = _rewrite(fmu_path(fmi), tmp_path / "x86.fmu", drop=_other(folders, x86))
    monkeypatch.setattr("fmpy.platform_tuple", "aarch64-linux")
    assert check_plant_fmu(only_arm, fmi) == only_arm.resolve()
    with pytest.raises(
        UserError, match=re.escape("no binary for this platform (binaries/aarch64-linux/")
    ):
        check_plant_fmu(only_x86, fmi)


def _other(folders: set[str], keep: str) -> tuple[str, ...]:
    return tuple(f"binaries/{f}/" for f in sorted(folders) if f != keep)

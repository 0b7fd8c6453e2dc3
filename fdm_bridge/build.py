"""Per-process build copy of a JSBSim aircraft with the inner-loop system added.

A ``<system>`` can only be added at load time, so the bundled aircraft folder is copied
into a fresh temporary folder (one per :class:`~fdm_bridge.aircraft.Aircraft`, hence per
process: two processes writing the same patched file corrupt it), the aircraft XML gets a
``<system file="dnf_inner_loop"/>`` line and the generated system XML is written beside it
(and the profile's ``[dispersion]``, :mod:`fdm_bridge.dispersion`).

The folder is removed when its Aircraft closes (or is collected). A process killed with
SIGKILL cannot remove it, so its name carries the host's name and the process's PID
(``dnfsim-MODEL@HOST-PID-*``) and every new build first removes the folders of this host's
processes that no longer exist (:func:`remove_orphans`; a folder of another host, e.g. a
container sharing the temporary folder, whose PIDs are not ours to judge, is left alone).
"""

import hashlib
import os
import shutil
import socket
import tempfile
from dataclasses import dataclass
from pathlib import Path

import jsbsim

from fdm_bridge import dispersion
from fdm_bridge.autopilot import SYSTEM_NAME, system_xml
from fdm_bridge.errors import FlightModelError
from fdm_bridge.profile import AircraftProfile

PREFIX = "dnfsim-"  # of a build folder's name: dnfsim-MODEL@HOST-PID-RANDOM


@dataclass(frozen=True)
class Build:
    """Paths of one build: ``root/aircraft/MODEL/MODEL.xml`` plus the system file."""

    root: Path
    aircraft_dir: Path
    engine_dir: Path
    systems_dir: Path


def jsbsim_root() -> Path:
    """The JSBSim data folder shipped with the Python package."""
    return Path(jsbsim.get_default_root_dir())


def inner_loop_fingerprint(
    profile: AircraftProfile, autopilot: str, dt_s: float = 1.0 / 120.0
) -> str:
    """A stable hash (SHA-256, hex) of the inner-loop system XML :func:`make_build` writes
    for ``profile`` and ``autopilot`` at ``dt_s``: it changes exactly when the inner loop
    does (gains, limits, climb table, structure), e.g. to key a cache of an identified
    model of the closed inner loop."""
    return hashlib.sha256(system_xml(profile, dt_s, autopilot).encode("utf-8")).hexdigest()


def make_build(profile: AircraftProfile, dt_s: float, autopilot: str = "classic") -> Build:
    """Copy ``profile.model`` into a new temporary folder and add the inner loop of
    ``autopilot`` (:data:`fdm_bridge.autopilot.AUTOPILOTS`).

    Raises
    ------
    FlightModelError
        If the model is not a bundled JSBSim aircraft or has no ``</fdm_config>``.
    """
    source = jsbsim_root() / "aircraft" / profile.model
    xml_name = f"{profile.model}.xml"
    if not (source / xml_name).is_file():
        raise FlightModelError(
            f"{profile.source}: model: no JSBSim aircraft {profile.model!r} in {source.parent}"
        )
    system = system_xml(profile, dt_s, autopilot)  # before any file: it validates
    remove_orphans()
    root = Path(tempfile.mkdtemp(prefix=f"{PREFIX}{profile.model}@{host_name()}-{os.getpid()}-"))
    target = root / "aircraft" / profile.model
    shutil.copytree(source, target)
    text = (target / xml_name).read_text(encoding="utf-8")
    # Before the model's own systems and FCS, so they see this step's commands.
    found = [text.find(tag) for tag in ("<system", "<flight_control", "</fdm_config>")]
    if max(found) < 0:
        raise FlightModelError(f"{source / xml_name}: no <system>, <flight_control> or end tag")
    anchor = min(i for i in found if i >= 0)
    line = f'<system file="{SYSTEM_NAME}"/>\n '
    text, thrust_system = dispersion.apply(text[:anchor] + line + text[anchor:], profile)
    (target / xml_name).write_text(text, encoding="utf-8")
    (target / f"{SYSTEM_NAME}.xml").write_text(system, encoding="utf-8")
    if thrust_system is not None:
        (target / f"{dispersion.SYSTEM_NAME}.xml").write_text(thrust_system, encoding="utf-8")
    return Build(
        root=root,
        aircraft_dir=root / "aircraft",
        engine_dir=jsbsim_root() / "engine",
        systems_dir=jsbsim_root() / "systems",
    )


def load_fdm(profile: AircraftProfile, build: Build, dt_s: float) -> jsbsim.FGFDMExec:
    """A quiet JSBSim executive with the build's copy of ``profile.model`` loaded, stepping
    ``dt_s``. The step is set before the model loads: JSBSim's control components (the
    inner loop's filters, integrators, rate limits) take the executive's step when they are
    built, so a step set after the load leaves them at JSBSim's default 1/120 s while the
    model runs at ``dt_s`` (at 240 Hz the inner loop ran twice as fast)."""
    os.environ["JSBSIM_DEBUG"] = "0"
    fdm = jsbsim.FGFDMExec(str(jsbsim_root()))
    fdm.set_debug_level(0)
    fdm.set_dt(dt_s)
    ok = fdm.load_model_with_paths(
        profile.model, str(build.aircraft_dir), str(build.engine_dir), str(build.systems_dir)
    )
    if not ok:
        raise FlightModelError(f"{profile.source}: JSBSim failed to load model {profile.model!r}")
    return fdm


def remove_build(build: Build) -> None:
    """Delete the build folder."""
    shutil.rmtree(build.root, ignore_errors=True)


def remove_orphans(folder: Path | None = None) -> list[Path]:
    """Delete the build folders in ``folder`` (the temporary folder by default) of this
    host's processes that no longer exist (``dnfsim-MODEL@HOST-PID-RANDOM``; a process of
    another user counts as alive); the folders deleted."""
    removed = []
    host = host_name()
    for path in Path(folder or tempfile.gettempdir()).glob(f"{PREFIX}*@{host}-*-*"):
        made_by, pid, _ = path.name.rsplit("-", 2)
        if not (made_by.rsplit("@", 1)[1] == host and pid.isdigit() and path.is_dir()):
            continue
        if _alive(int(pid)):
            continue
        shutil.rmtree(path, ignore_errors=True)
        removed.append(path)
    return removed


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)  # no signal: only whether it exists
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # another user's
    return True


def host_name() -> str:
    """This host's name as a build folder's name holds it."""
    return socket.gethostname().replace("/", "_").replace("@", "_") or "host"

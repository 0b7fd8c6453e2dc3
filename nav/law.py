r"""The guidance-law interface: any law the kinematic model, the ladder's rungs and the JSBSim
flight can fly, and how a law is named.

A law is made for one scenario (and, when it flies an aircraft, for that aircraft's limits)
and then called at every guidance sample with the vehicle's state in workspace units:

``n = (x, y, z, phi1, phi2, phi3)``: position NED (units) and bank, elevation, azimuth
(rad). For an aircraft the elevation is its flight-path angle and the azimuth its course
(the direction of its velocity), so that the same law sees the same kind of state on every
model.

It returns a :class:`Command`: the forward speed ``u`` (units/s, negative to move
backwards), the desired attitude ``phi_d`` and the Euler-angle rates of eq. (4b),
``omega_i = k_phi_i wrap(phi_id - phi_i)``, which the kinematic model of eq. (2)
integrates, plus diagnostics (V and grad V where the law has a navigation function, NaN
otherwise). ``backwards`` is 1 where the law points the nose *against* the motion it
wants (the paper's law on the front side of the target, ``x > 0``, arrives backwards):
an aircraft then flies the motion, not the nose (:mod:`fdm_bridge.guidance`).

Naming a law:

* a built-in name, :data:`BUILTIN` (``dnf``, the paper's law of eq. 4, is the default), in
  a scenario's ``[control] law``, a batch sweep of ``control.law`` or ``--law``;
* ``FILE.py:OBJECT``, with ``--law`` on the command line only: ``OBJECT(scenario, vehicle)``
  returns a callable ``law(n)`` giving ``(u, phi1_d, phi2_d, phi3_d)`` or a
  :class:`LawOutput` (see ``examples/``). That file is the user's own code, run because
  they asked for it; nothing in a scenario or batch file is ever executed. Its commands are
  checked (shape, finite numbers) at every call: a bad one is a one-line
  :class:`LawError` naming the law.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

from nav.control import Command, Controller, wrap_angle
from nav.errors import InputError
from nav.fixedwing import fixedwing_law
from nav.navfun import DipolarNavigationFunction
from nav.peers.apf import potential_field_law
from nav.peers.follow import l1_law, vector_field_law
from nav.peers.planned import planned_law

if TYPE_CHECKING:
    from nav.scenario import Scenario

NAN = math.nan
DEFAULT_LAW = "dnf"


class LawError(InputError):
    """A law that cannot be loaded, or returned a command that cannot be flown."""


@dataclass(frozen=True)
class VehicleLimits:
    """What a law may know of the vehicle it guides, in workspace units (``None`` where it
    guides the paper's unconstrained kinematic vehicle).

    Attributes
    ----------
    floor_speed, cruise_speed : the slowest speed flown in turns and the cruise, units/s.
    max_turn_rate : the turn-rate cap at cruise, rad/s.
    min_turn_radius : cruise speed over the turn-rate cap, units.
    max_climb, max_descent : sustained flight-path angles, rad (both positive).
    """

    floor_speed: float
    cruise_speed: float
    max_turn_rate: float
    min_turn_radius: float
    max_climb: float
    max_descent: float


class LawOutput(NamedTuple):
    """What a user's law may return (the last five are optional diagnostics)."""

    u: float
    phi1_d: float
    phi2_d: float
    phi3_d: float
    v: float = NAN
    v_x: float = NAN
    v_y: float = NAN
    v_z: float = NAN
    backwards: bool = False


Law = Callable[[Sequence[float]], Command]


def paper_law(scenario: Scenario, vehicle: VehicleLimits | None = None) -> Law:
    """The law of eq. (4a)/(4b) with the scenario's gains (:class:`nav.Controller`)."""
    return Controller(DipolarNavigationFunction.from_scenario(scenario), scenario.control)


def pure_pursuit(scenario: Scenario, vehicle: VehicleLimits | None = None) -> Law:
    """The baseline: fly straight at the target at a constant speed, no obstacle avoidance.

    ``u = u_max`` (the scenario's speed cap; the vehicle's cruise when it has limits),
    azimuth and elevation of the line of sight to the target, wings level.
    """
    tx, ty, tz = scenario.target_ned
    speed = vehicle.cruise_speed if vehicle else (scenario.control.u_max or 1.0)
    k1, k2, k3 = scenario.control.k_phi

    def law(n: Sequence[float]) -> Command:
        x, y, z, phi1, phi2, phi3 = n
        dx, dy, dz = tx - x, ty - y, tz - z
        phi3_d = math.atan2(dy, dx)
        phi2_d = math.atan2(-dz, math.hypot(dx, dy))
        return Command(
            speed,
            k1 * wrap_angle(-phi1),  # eq. (4b) with phi1_d = 0
            k2 * wrap_angle(phi2_d - phi2),
            k3 * wrap_angle(phi3_d - phi3),
            0.0, phi2_d, phi3_d, NAN, NAN, NAN, NAN, NAN, speed, 0.0,
        )  # fmt: skip

    return law


BUILTIN: dict[str, Callable[..., Law]] = {
    "dnf": paper_law,
    "pure-pursuit": pure_pursuit,
    "dnf-fixedwing": fixedwing_law,
    "l1": l1_law,  # Park, Deyst & How 2004 on the default path (nav.peers.follow)
    "vector-field": vector_field_law,  # Nelson, Barber, McLain & Beard 2007 (nav.peers.follow)
    "potential-field": potential_field_law,  # Khatib 1986 (nav.peers.apf)
    "planned": planned_law,  # OMPL RRT* on the Dubins airplane, flown by l1 (nav.peers.planned)
}
"""Built-in laws by name (``dnf-fixedwing``: :mod:`nav.fixedwing`; the peers:
:mod:`nav.peers`, docs/peers.md)."""


def check_law_name(name: str, where: str, allow_files: bool = False) -> str:
    """Raise :class:`LawError` unless ``name`` is a built-in law (or, with
    ``allow_files``, ``FILE.py:OBJECT``: only a law the user names on the command line is
    code they chose to run; a scenario or batch file names built-in laws only)."""
    if name in BUILTIN or (allow_files and _split_file_spec(name) is not None):
        return name
    own = "; FILE.py:OBJECT for your own" if allow_files else (
        "; your own FILE.py:OBJECT only with --law on the command line"
    )  # fmt: skip
    raise LawError(f"{where}: unknown law {name!r} (built-in: {', '.join(BUILTIN)}{own})")


def _split_file_spec(name: str) -> tuple[Path, str] | None:
    path, sep, obj = name.rpartition(":")
    if sep and path.endswith(".py") and obj.isidentifier():
        return Path(path), obj
    return None


def make_law(name: str, scenario: Scenario, vehicle: VehicleLimits | None = None) -> Law:
    """The law ``name`` made for ``scenario`` (and ``vehicle``): a callable ``n -> Command``.

    Raises
    ------
    LawError
        Unknown name, a file that cannot be imported, an object that is not callable, or a
        factory that raises.
    """
    if name in BUILTIN:
        return _named(BUILTIN[name](scenario, vehicle), name)
    spec = _split_file_spec(name)
    if spec is None:
        check_law_name(name, "--law", allow_files=True)
    path, obj = spec  # type: ignore[misc]
    factory = _load_object(path, obj, name)
    try:
        user_law = factory(scenario, vehicle)
    except Exception as err:  # the user's code: any failure is theirs, reported in one line
        raise LawError(f"law {name}: making the law failed: {type(err).__name__}: {err}") from None
    if not callable(user_law):
        raise LawError(f"law {name}: {obj}(scenario, vehicle) returned {user_law!r}, not a law")
    return _named(checked_law(user_law, name, scenario.control.k_phi, scenario.target_ned,
                              scenario.target_azimuth), name)  # fmt: skip


def _named(law: Law, name: str) -> Law:
    """``law`` with its name (what results record as the law flown)."""
    law.name = name  # type: ignore[attr-defined]
    return law


def law_name(law: Law, default: str) -> str:
    """The name :func:`make_law` gave ``law`` (``default`` for a law made otherwise)."""
    return getattr(law, "name", default)


def _load_object(path: Path, obj: str, name: str) -> Any:
    if not path.is_file():
        raise LawError(f"law {name}: {path}: no such file")
    module_name = f"dnfsim_user_law_{abs(hash(str(path.resolve())))}"
    module_spec = importlib.util.spec_from_file_location(module_name, path)
    if module_spec is None or module_spec.loader is None:
        raise LawError(f"law {name}: {path}: not a Python file")
    module = importlib.util.module_from_spec(module_spec)
    sys.modules[module_name] = module  # picklable for the batch and log worker processes
    try:
        module_spec.loader.exec_module(module)
    except Exception as err:
        raise LawError(
            f"law {name}: importing {path} failed: {type(err).__name__}: {err}"
        ) from None
    factory = getattr(module, obj, None)
    if factory is None:
        raise LawError(f"law {name}: {path} has no {obj!r}")
    if not callable(factory):
        raise LawError(f"law {name}: {path}: {obj} is not callable")
    return factory


def checked_law(
    user_law: Callable[[Sequence[float]], Any],
    name: str,
    k_phi: tuple[float, float, float],
    target_ned: tuple[float, float, float],
    target_azimuth: float,
) -> Law:
    """Wrap a user's law: check each command and complete it into a :class:`Command`
    (the rates of eq. (4b) with the scenario's gains, ``x_along`` for the logs). A
    :class:`Command` itself (what the built-in laws return: a law made of them keeps their
    rates and diagnostics) is taken as it is once its numbers are checked."""
    k1, k2, k3 = k_phi
    tx, ty, _ = target_ned
    jx, jy = math.cos(target_azimuth), math.sin(target_azimuth)

    def law(n: Sequence[float]) -> Command:
        try:
            out = user_law(n)
        except Exception as err:
            raise LawError(
                f"law {name}: raised at n = {[round(v, 6) for v in n]}: {type(err).__name__}: {err}"
            ) from None
        if isinstance(out, Command):  # what the models take: the speed, rates and attitude
            if not all(isinstance(v, float | int) and math.isfinite(v) for v in out[:7]):
                raise LawError(f"law {name}: returned a non-finite command {tuple(out[:7])}")
            return out
        try:
            values = LawOutput(*out)
        except TypeError:
            raise LawError(
                f"law {name}: returned {out!r}: expected (u, phi1_d, phi2_d, phi3_d) or a "
                "nav.law.LawOutput"
            ) from None
        numbers = values[:8]
        if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in numbers):
            raise LawError(f"law {name}: returned {out!r}: not numbers")
        if not all(math.isfinite(v) for v in numbers[:4]):
            raise LawError(f"law {name}: returned a non-finite command {tuple(numbers[:4])}")
        u, phi1_d, phi2_d, phi3_d = (float(v) for v in numbers[:4])
        x, y, _, phi1, phi2, phi3 = n
        return Command(
            u,
            k1 * wrap_angle(phi1_d - phi1),  # eq. (4b)
            k2 * wrap_angle(phi2_d - phi2),
            k3 * wrap_angle(phi3_d - phi3),
            phi1_d, phi2_d, phi3_d,
            float(values.v), float(values.v_x), float(values.v_y), float(values.v_z),
            (x - tx) * jx + (y - ty) * jy,
            u,
            1.0 if values.backwards else 0.0,
        )  # fmt: skip

    return law

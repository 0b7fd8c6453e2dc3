"""XML text of the standard JSBSim flight-control components the autopilots are made of.

Each helper returns one component (or a small group) as a string; values are written with
``repr`` so that the XML text, hence :func:`fdm_bridge.build.inner_loop_fingerprint`, is a
pure function of the profile. A value argument is either a number (written as a literal) or
a property name (JSBSim reads it at every run: used for scheduled gains and limits).
"""

from fdm_bridge.properties import INTEGRATOR_START

Value = float | str


def prop(name: str) -> str:
    """``<property>name</property>`` (a leading ``-`` negates it)."""
    return f"<property>{name}</property>"


def v(value: float) -> str:
    """``<value>...</value>``."""
    return f"<value>{value!r}</value>"


def param(value: Value) -> str:
    """A component parameter (gain, limit): a number literal or a property name."""
    return value if isinstance(value, str) else repr(value)


def clipto(low: Value, high: Value) -> str:
    return f"<clipto><min>{param(low)}</min><max>{param(high)}</max></clipto>"


def function(name: str, body: str, clip: tuple[Value, Value] | None = None) -> str:
    """An ``<fcs_function>`` writing ``name``; ``clip`` limits its output."""
    clip_text = clipto(*clip) if clip else ""
    return f'<fcs_function name="{name}"><function>{body}</function>{clip_text}</fcs_function>'


def pid(
    name: str,
    signed_input: str,
    kp: Value,
    ki: Value,
    kd: Value = 0.0,
    pvdot: str = "",
    trigger: str = "",
) -> str:
    """A ``<pid>``: ``kp * in + ki * integral(in) + kd * pvdot`` (``pvdot``: the measured
    rate the D term uses, else JSBSim differentiates the input). The integrator holds while
    ``trigger`` is non-zero; its start is ``name`` + :data:`INTEGRATOR_START`."""
    assert not name.endswith(INTEGRATOR_START)
    return (
        f'<pid name="{name}"><input>{signed_input}</input><kp>{param(kp)}</kp>'
        f"<ki>{param(ki)}</ki><kd>{param(kd)}</kd>"
        f"{f'<pvdot>{pvdot}</pvdot>' if pvdot else ''}"
        f"{f'<trigger>{trigger}</trigger>' if trigger else ''}</pid>"
    )


def actuator(
    name: str, signed_input: str, rate: Value, limits: tuple[Value, Value], output: str = ""
) -> str:
    """An ``<actuator>``: rate limit, then clip (its first run is not rate limited)."""
    out = f"<output>{output}</output>" if output else ""
    return (
        f'<actuator name="{name}"><input>{signed_input}</input><rate_limit>{param(rate)}'
        f"</rate_limit>{clipto(*limits)}{out}</actuator>"
    )


def slew(name: str, signed_input: str, rate: Value) -> str:
    """An ``<actuator>`` used as a slew (rate) limiter only."""
    return (
        f'<actuator name="{name}"><input>{signed_input}</input>'
        f"<rate_limit>{param(rate)}</rate_limit></actuator>"
    )


def washout(name: str, signed_input: str, corner_rps: float) -> str:
    """A ``<washout_filter>`` s / (s + corner): passes changes, removes the steady part.

    JSBSim's filters output 0 on their first run and take 0 as the past input: feed them a
    signal that is 0 at the start (e.g. a rate minus its trimmed value)."""
    return (
        f'<washout_filter name="{name}"><input>{signed_input}</input>'
        f"<c1>{corner_rps!r}</c1></washout_filter>"
    )


def lag(name: str, signed_input: str, corner_rps: float) -> str:
    """A ``<lag_filter>`` corner / (s + corner): a first-order low pass (same first-run
    caveat as :func:`washout`)."""
    return (
        f'<lag_filter name="{name}"><input>{signed_input}</input>'
        f"<c1>{corner_rps!r}</c1></lag_filter>"
    )


def integrator(name: str, signed_input: str, gain: float) -> str:
    """An ``<integrator>``: ``gain`` times the integral of the input from 0 at the first
    run (trapezoidal, over the channel's own time step)."""
    return f'<integrator name="{name}"><input>{signed_input}</input><c1>{gain!r}</c1></integrator>'


def table(
    rows: tuple[str, list[float]],
    columns: tuple[str, list[float]],
    layers: tuple[str, list[float]] | None,
    data: list,
) -> str:
    """A ``<table>`` (2-D: ``data[row][column]``; 3-D: ``data[layer][row][column]``),
    linearly interpolated and clamped at its edges, inside a function body."""
    row_prop, row_points = rows
    col_prop, col_points = columns
    head = (
        f'<independentVar lookup="row">{row_prop}</independentVar>'
        f'<independentVar lookup="column">{col_prop}</independentVar>'
    )

    def block(grid: list[list[float]]) -> str:
        lines = [" ".join(repr(c) for c in col_points)]
        lines += [
            f"{r!r} " + " ".join(repr(x) for x in row)
            for r, row in zip(row_points, grid, strict=True)
        ]
        return "\n".join(lines)

    if layers is None:
        return f"<table>{head}<tableData>\n{block(data)}\n</tableData></table>"
    layer_prop, layer_points = layers
    head += f'<independentVar lookup="table">{layer_prop}</independentVar>'
    body = "".join(
        f'<tableData breakPoint="{p!r}">\n{block(grid)}\n</tableData>'
        for p, grid in zip(layer_points, data, strict=True)
    )
    return f"<table>{head}{body}</table>"


def operand(value: Value) -> str:
    """A function operand: ``<value>`` for a number, ``<property>`` for a name."""
    return prop(value) if isinstance(value, str) else v(value)


def clamp(body: str, low: str, high: str) -> str:
    """``min(max(body, low), high)`` inside a function body (``low``, ``high``: operands,
    e.g. from :func:`operand`)."""
    return f"<max><min>{body}{high}</min>{low}</max>"


def positive_part(body: str) -> str:
    """``max(body, 0)`` inside a function body."""
    return f"<max>{body}{v(0.0)}</max>"

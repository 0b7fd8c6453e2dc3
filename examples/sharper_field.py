"""dnf-fixedwing on a sharper field: the experiment of docs/dnf-fixedwing.md ("A larger k").

The suite's clutter families fly the navigation function with k = 4, where among many
obstacles the field is flat far from the target and the aircraft drifts until its
timeout. These laws are ``dnf-fixedwing`` on the same scenario with ``k = 12``
(:func:`k12`), and on top of that with every obstacle inflated by half a minimum turn
radius, flying the scenario's own obstacles' field once inside an inflated one (or beyond
the world's shrunk boundary), where the inflated field has no direction
(:func:`k12_inflated`). Neither is shipped as a law: on the
suite's ``train`` seeds they reach the target far more often and collide (the table in the
docs). Score them, alone and under the safety layer, on the train seeds:

    dnfsim suite examples/sharper_field.py:k12 examples/sharper_field.py:k12_inflated \
        examples/sharper_field.py:k12_inflated+backup --split train --rungs envelope
"""

import dataclasses
import math

from nav.fixedwing import fixedwing_law

K = 12.0  # the sharper field's exponent (the suite's scenarios have 4)
INFLATION = 0.5  # of a minimum turn radius, added to the vehicle's radius


def _sharper(scenario, k=K, extra_radius=0.0):
    """``scenario`` with navigation exponent ``k`` and ``extra_radius`` (units) on the
    vehicle's radius (every obstacle's clearance grows by it)."""
    ws = scenario.workspace
    return dataclasses.replace(
        scenario,
        navigation=dataclasses.replace(scenario.navigation, k=k),
        workspace=dataclasses.replace(ws, vehicle_radius=ws.vehicle_radius + extra_radius),
    )


def k12(scenario, vehicle):
    """dnf-fixedwing on V with k = 12."""
    return fixedwing_law(_sharper(scenario), vehicle)


def k12_inflated(scenario, vehicle):
    """dnf-fixedwing on V with k = 12 and the obstacles inflated by half a turn radius;
    inside an inflation, the law of the scenario's own obstacles (k = 12). Both laws see
    every state (their helix, turn side and guard stay current)."""
    own = fixedwing_law(_sharper(scenario), vehicle)
    inflated_scenario = _sharper(scenario, extra_radius=INFLATION * own.params.turn_radius)
    inflated = fixedwing_law(inflated_scenario, vehicle)
    # the inflated free space (the inflation shrinks the world too), as the loop checks it
    centers, radii_sum, world = inflated_scenario.workspace.chord_geometry()
    zones = list(zip(centers, radii_sum, strict=True))

    def law(n):
        cmd_inflated, cmd_own = inflated(n), own(n)
        p = n[:3]
        inside = math.hypot(*p) >= world or any(math.dist(p, c) < r for c, r in zones)
        return cmd_own if inside else cmd_inflated

    return law

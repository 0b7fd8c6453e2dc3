"""dnf-fixedwing on a field whose obstacles have a bounded reach: the experiment of
docs/dnf-fixedwing.md ("Obstacles of bounded reach").

Among many obstacles the suite's field (k = 4) is flat far from the target: every obstacle,
however far, repels with 2 e_i / (k g_i), and a few distant ones cancel the target's pull.
:class:`nav.navfun.DipolarNavigationFunction`'s ``reach`` D replaces each g_i by
g_i g_0i / (g_i + g_0i), the paper's term within about D of the obstacle's surface and a
constant beyond it (its repulsion decays as |e_i|^-3). These laws fly ``dnf-fixedwing`` on
that field, the capture sphere's guard keeping the law's own reach (``GUARD_REACH``, 3.5 R):
:func:`reach1` (D = one
minimum turn radius R), :func:`reach2` (D = 2 R) and :func:`reach1_ahead` (D = R, the field
evaluated half a turn radius ahead of the aircraft along its velocity while it is more than
4 R from the target). None is shipped as a law: on the suite's ``train`` seeds they reach the
target far more often and collide more (the table in the docs). Under the safety layer
(``reach1+backup``: its backups' lead-ins let it follow the law between obstacles) reach1
does not collide on the held-out fields. Score them on the train seeds:

    dnfsim suite dnf-fixedwing examples/bounded_reach.py:reach1 \
        examples/bounded_reach.py:reach1_ahead examples/bounded_reach.py:reach1+backup \
        --split train --rungs envelope
"""

import math

from nav.fixedwing import fixedwing_law

AHEAD = 0.5  # reach1_ahead's look-ahead, in minimum turn radii
NEAR = 4.0  # ... and the distance to the target (turn radii) within which it looks nowhere


def reach1(scenario, vehicle):
    """dnf-fixedwing, every obstacle's reach one minimum turn radius."""
    return fixedwing_law(scenario, vehicle, reach_turn_radii=1.0)


def reach2(scenario, vehicle):
    """dnf-fixedwing, every obstacle's reach two minimum turn radii."""
    return fixedwing_law(scenario, vehicle, reach_turn_radii=2.0)


def reach1_ahead(scenario, vehicle):
    """:func:`reach1` seeing the state :data:`AHEAD` turn radii ahead along its velocity
    (bank, elevation and course unchanged) while farther than :data:`NEAR` turn radii from
    the target: an obstacle is felt that much earlier."""
    law = reach1(scenario, vehicle)
    ahead = AHEAD * law.params.turn_radius
    tx, ty, tz = scenario.target_ned
    near2 = (NEAR * law.params.turn_radius) ** 2

    def looking_ahead(n):
        x, y, z, bank, gamma, course = n[:6]
        if (x - tx) ** 2 + (y - ty) ** 2 + (z - tz) ** 2 > near2:
            horizontal = ahead * math.cos(gamma)
            x, y = x + horizontal * math.cos(course), y + horizontal * math.sin(course)
            z -= ahead * math.sin(gamma)  # NED: a climb (gamma > 0) is up
        return law((x, y, z, bank, gamma, course))

    return looking_ahead

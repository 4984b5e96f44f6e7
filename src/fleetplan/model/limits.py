"""Kinematic limits: the scenario's defaults and a vehicle's departures from them."""

from __future__ import annotations

from typing import Any

from pydantic import field_validator

from fleetplan.model.errors import fail
from fleetplan.model.fields import Flag, PositiveNumber, SchemaModel

__all__ = ["Limits", "LimitsOverride"]


class Limits(SchemaModel):
    """Kinematic limits of one vehicle (SI units).

    ``v_max`` (m/s) bounds the speed, ``a_t_max`` the tangential and ``a_r_max`` the radial
    (centripetal, ``v^2 * curvature``) acceleration (m/s^2). With ``friction_ellipse`` the two
    accelerations share one budget, ``(a_t/a_t_max)^2 + (a_r/a_r_max)^2 <= 1`` (paper eq. 24);
    otherwise each is bounded on its own (a box). ``yaw_rate_max`` (rad/s) and ``curvature_max``
    (1/m) are optional extra bounds; ``allow_reverse`` lets the planner drive backwards.
    """

    v_max: PositiveNumber
    a_t_max: PositiveNumber
    a_r_max: PositiveNumber
    friction_ellipse: Flag = False
    yaw_rate_max: PositiveNumber | None = None
    curvature_max: PositiveNumber | None = None
    allow_reverse: Flag = False


class LimitsOverride(SchemaModel):
    """A vehicle's departures from the scenario's default :class:`Limits`.

    An absent key inherits the default. ``yaw_rate_max: null`` or ``curvature_max: null`` removes
    that bound for this vehicle; ``null`` for the other keys is an error (they always exist).
    """

    v_max: PositiveNumber | None = None
    a_t_max: PositiveNumber | None = None
    a_r_max: PositiveNumber | None = None
    friction_ellipse: Flag | None = None
    yaw_rate_max: PositiveNumber | None = None
    curvature_max: PositiveNumber | None = None
    allow_reverse: Flag | None = None

    @field_validator("v_max", "a_t_max", "a_r_max", "friction_ellipse", "allow_reverse")
    @classmethod
    def _no_null(cls, value: Any) -> Any:
        # Defaults are not validated, so this only sees an explicit null.
        if value is None:
            fail("must not be null (leave the key out to use the default)")
        return value

    def applied_to(self, defaults: Limits) -> Limits:
        """``defaults`` with the keys given in this override replaced."""
        return defaults.model_copy(update=self.model_dump(exclude_unset=True))

"""What the hand holds, by the executor's account: the object last grasped and where the TCP is in it.

The fingers alone tell whether that object is still there: holding it means an opening within
``width_tolerance`` of its width across the pads. The pick skill records the grasp, the place skill
the release; the executor forgets an object the fingers no longer match. Lengths in m.
"""

from __future__ import annotations

from collections.abc import Mapping

from dlgp_interfaces.transforms import Pose

from dlgp_control.phases import Observation


class Grip:
    """The object in the hand (``held``) and the TCP's pose in that object's frame (``offset``)."""

    def __init__(self, widths: Mapping[str, float], width_tolerance: float) -> None:
        """``widths``: each object's width across the pads (m); ``width_tolerance`` (m)."""
        self._widths = dict(widths)
        self._tolerance = width_tolerance
        self._held: str | None = None
        self._offset: Pose | None = None

    @property
    def held(self) -> str | None:
        """The object last grasped and not released since (whether or not the fingers still match it)."""
        return self._held

    @property
    def offset(self) -> Pose | None:
        """Pose of the TCP in the held object's frame, as grasped (None with nothing held)."""
        return self._offset

    def take(self, name: str, offset: Pose) -> None:
        """The fingers closed on ``name`` with the TCP at ``offset`` in its frame."""
        self._held, self._offset = name, offset

    def release(self) -> None:
        """The fingers opened: nothing is held any more."""
        self._held, self._offset = None, None

    def holds(self, finger_width: float) -> str | None:
        """The held object if the finger width (m) matches its width, else None."""
        if self._held is None:
            return None
        width = self._widths[self._held]
        return self._held if abs(finger_width - width) <= self._tolerance else None

    def forget_unless_held(self, finger_width: float) -> None:
        """Forget the held object if the fingers (``finger_width``, m) no longer match it."""
        if self._held is not None and self.holds(finger_width) is None:
            self.release()

    def dropped(self, name: str, obs: Observation) -> str | None:
        """Why the action fails if ``name`` is not in the hand any more (None while it is)."""
        if self.holds(obs.finger_width) != name:
            return f"dropped {name} (finger width {obs.finger_width:.3f} m)"
        return None

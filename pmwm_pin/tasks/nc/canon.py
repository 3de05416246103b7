"""LinuxCNC's canonical layer, as far as a tool path needs it: offsets, units, feeds, dwells.

rs274 prints motions in *program* coordinates (the current work system) and prints the
offsets apart. LinuxCNC's canonical layer (``emccanon.cc``) turns a program point p into the
machine's, here the workpiece frame {P}, as

    machine = Rz(xy_rotation) · (p + g92) + g5x + tool

with the G92 offset, the XY rotation of the work system (G10 L2 R, degrees), the G54-G59.3
offset and the tool length offset (G43: the tool table's offsets). The offsets arrive in the
program's length units of the moment they are set. The model's TCP is the gauge point of a
tool of length zero, so a tool length offset moves the TCP along z_P, away from the work,
by the tool's length, as it moves a 3-axis machine's spindle nose.

Every canonical call rs274 can print is classified here: it moves the tool (:data:`MOTIONS`;
:data:`SPLINES` along a G5, G5.1 or G5.2 spline, :mod:`.spline`),
sets state the path uses (:data:`STATE`), does not move the tool nor change the timing
(:data:`INERT`: coolant, spindle on/off, tool selection, messages, overrides ...), or is
refused with the reason (:data:`REFUSED`). A call in none of them is refused as unknown.
"""

from __future__ import annotations

import math

import numpy as np

MOTIONS = frozenset({"STRAIGHT_TRAVERSE", "STRAIGHT_FEED", "ARC_FEED"})
SPLINES = frozenset({"NURBS_FEED"})
STATE = frozenset({"USE_LENGTH_UNITS", "SET_FEED_RATE", "SET_FEED_MODE", "SELECT_PLANE",
                   "SET_G5X_OFFSET", "SET_G92_OFFSET", "SET_XY_ROTATION",
                   "USE_TOOL_LENGTH_OFFSET", "SET_SPINDLE_SPEED", "DWELL"})
INERT = frozenset({
    "COMMENT", "MESSAGE", "LOG", "LOGOPEN", "LOGAPPEND", "LOGCLOSE", "FLOOD_ON", "FLOOD_OFF",
    "MIST_ON", "MIST_OFF", "START_SPINDLE_CLOCKWISE", "START_SPINDLE_COUNTERCLOCKWISE",
    "STOP_SPINDLE_TURNING", "SET_SPINDLE_MODE", "ORIENT_SPINDLE",
    "SPINDLE.0.WAIT_ORIENT_COMPLETE", "USE_NO_SPINDLE_FORCE", "SELECT_TOOL", "START_CHANGE",
    "CHANGE_TOOL", "CHANGE_TOOL_NUMBER", "RELOAD_TOOLDATA", "SET_TOOL_TABLE_ENTRY",
    # cutter compensation: rs274 applies it to the path it prints; these only report it
    "SET_CUTTER_RADIUS_COMPENSATION", "START_CUTTER_RADIUS_COMPENSATION",
    "STOP_CUTTER_RADIUS_COMPENSATION", "STOP_SPEED_FEED_SYNCH",
    "SET_FEED_REFERENCE", "SET_MOTION_CONTROL_MODE", "SET_NAIVECAM_TOLERANCE",
    "SET_TRAVERSE_RATE", "ENABLE_FEED_OVERRIDE", "DISABLE_FEED_OVERRIDE",
    "ENABLE_SPEED_OVERRIDE", "DISABLE_SPEED_OVERRIDE", "ENABLE_ADAPTIVE_FEED",
    "DISABLE_ADAPTIVE_FEED", "ENABLE_FEED_HOLD", "DISABLE_FEED_HOLD", "SET_AUX_OUTPUT_BIT",
    "CLEAR_AUX_OUTPUT_BIT", "SET_AUX_OUTPUT_VALUE", "SET_MOTION_OUTPUT_BIT",
    "CLEAR_MOTION_OUTPUT_BIT", "SET_MOTION_OUTPUT_VALUE", "TURN_PROBE_ON", "TURN_PROBE_OFF",
    "ON_RESET", "PROGRAM_END", "PROGRAM_STOP", "OPTIONAL_PROGRAM_STOP", "FINISH",
    "CLAMP_AXIS", "UNCLAMP_AXIS", "IO_PLUGIN_CALL"})
REFUSED = {
    "STRAIGHT_PROBE": "G38 probing cannot be simulated (where the probe trips is unknown)",
    "RIGID_TAP": "spindle-synchronised motion (G33, G33.1, G76) is not simulated",
    "START_SPEED_FEED_SYNCH": "spindle-synchronised motion (G33, G33.1, G76) is not simulated",
    "START_SPEED_FEED_SYNC": "spindle-synchronised motion (G33, G33.1, G76) is not simulated",
    "NURBS_G5_FEED": "G5.2 NURBS cannot be followed: rs274 does not print their control "
                     "points",
    "NURBS_G6_FEED": "G6.2 NURBS cannot be followed: rs274 does not print their control "
                     "points",
    "SPINDLE_RETRACT": "a spindle retract motion is not simulated",
    "SPINDLE_RETRACT_TRAVERSE": "a spindle retract motion is not simulated",
    "PALLET_SHUTTLE": "a pallet shuttle is not simulated",
}
UNITS = {"CANON_UNITS_MM": 1e-3, "CANON_UNITS_INCHES": 0.0254, "CANON_UNITS_CM": 1e-2}
#: rotary positions below this count as zero (rs274 prints 4 decimals)
ROTARY_ZERO = 1e-9


def numbers(args: tuple[str, ...]) -> list[float]:
    """The numbers of a call's arguments (``USE_TOOL_LENGTH_OFFSET`` groups them by 3)."""
    return [float(x) for a in args for x in a.split()]


class Canon:
    """The state of the canonical layer along a program (lengths in m, in {P})."""

    def __init__(self):
        self.scale = 1e-3  # program length unit [m]
        self.g5x = np.zeros(6)  # x, y, z [m]; a, b, c [deg]
        self.g92 = np.zeros(6)
        self.tool = np.zeros(6)
        self.rotation = 0.0  # [deg] about z
        self.feed = math.nan  # [program units/min], or per revolution (per_rev)
        self.per_rev = False
        self.spindle = 0.0  # [rev/min]

    def set(self, name: str, args: tuple[str, ...]) -> float:
        """Apply a :data:`STATE` call; returns a dwell [s] (0 for the others)."""
        if name == "USE_LENGTH_UNITS":
            self.scale = UNITS.get(args[0], self.scale)
        elif name == "SET_FEED_RATE":
            self.feed = float(args[0])
        elif name == "SET_FEED_MODE":
            self.per_rev = int(float(args[1])) == 1
        elif name == "SET_SPINDLE_SPEED":
            self.spindle = abs(float(args[-1]))
        elif name == "DWELL":
            return float(args[0])
        elif name in ("SET_G5X_OFFSET", "SET_G92_OFFSET", "USE_TOOL_LENGTH_OFFSET"):
            values = numbers(args)[1:] if name == "SET_G5X_OFFSET" else numbers(args)
            offset = np.array(values[:6] + [0.0] * (6 - len(values[:6])))
            offset[:3] *= self.scale
            setattr(self, {"SET_G5X_OFFSET": "g5x", "SET_G92_OFFSET": "g92",
                           "USE_TOOL_LENGTH_OFFSET": "tool"}[name], offset)
        elif name == "SET_XY_ROTATION":
            self.rotation = float(args[0])
        return 0.0

    def _rz(self) -> np.ndarray:
        c, s = math.cos(math.radians(self.rotation)), math.sin(math.radians(self.rotation))
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def machine(self, prog: np.ndarray) -> np.ndarray:
        """Program points (..., 3) [m] in {P}: ``Rz · (p + g92) + g5x + tool``."""
        return (prog + self.g92[:3]) @ self._rz().T + self.g5x[:3] + self.tool[:3]

    def program(self, machine: np.ndarray) -> np.ndarray:
        """The inverse of :meth:`machine`."""
        return (machine - self.g5x[:3] - self.tool[:3]) @ self._rz() - self.g92[:3]

    def rotary(self, abc: list[float]) -> float:
        """The largest machine rotary position [deg] of program A, B, C (with the offsets)."""
        return float(np.max(np.abs(np.asarray(abc) + self.g92[3:] + self.g5x[3:]
                                   + self.tool[3:])))

    def feed_speed(self) -> tuple[float, str]:
        """The feed [m/s] of the next feed move, and the F as written (for errors)."""
        if self.per_rev:
            return (self.feed * self.spindle * self.scale / 60.0,
                    f"F{self.feed:g} per revolution at S{self.spindle:g}")
        return self.feed * self.scale / 60.0, f"F{self.feed:g}"

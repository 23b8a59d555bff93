"""Control laws written in Python, flown by the C++ simulator (dobibs.run(..., controller=law)).

    class PD(dobibs.Controller):
        log_channels = [("e_p", 3, "m", "position error p - p_d in N")]
        def __init__(self, kp=6.0, kd=4.0, m=1.6, g=9.81):
            super().__init__()
            self.kp, self.kd, self.m, self.g = kp, kd, m, g
        def reset(self):
            pass
        def step(self, t, state, reference, dt):
            ...
            self.log["e_p"] = e_p
            return collective, torques

Frames and units are the simulator's (docs/model.md): N is north-east-down, B is
front-right-down; the collective u [N] acts along -b3, the torques tau [N m] in B.
"""


class ControllerError(RuntimeError):
    """A Python controller failed during a run: an exception in reset()/step() (the message holds
    its traceback), a return value of the wrong shape, or a declared log channel left unwritten.
    The run is abandoned; nothing is written."""


class State:
    """What step() sees at a tick: the measurement (or estimate) of the vehicle's state.

    position  p in N [m] (3,)        velocity  v in N [m/s] (3,)
    R         R_NB, body to N (3, 3)  omega     body rate in B [rad/s] (3,)

    The arrays are refilled in place at every tick: copy them to keep values across ticks.
    """

    __slots__ = ("position", "velocity", "R", "omega")

    def __init__(self, position, velocity, R, omega):  # noqa: N803 - R_NB
        self.position, self.velocity, self.R, self.omega = position, velocity, R, omega

    def __repr__(self):
        return (f"State(position={self.position.tolist()}, velocity={self.velocity.tolist()}, "
                f"omega={self.omega.tolist()})")


class Reference:
    """The reference at a tick: p_d and its first four derivatives in N.

    derivatives (5, 3): rows p_d, p_d', p_d'', p_d''', p_d'''' [m, m/s, m/s^2, m/s^3, m/s^4];
    position, velocity, acceleration, jerk, snap are views of its rows. Refilled in place.
    """

    __slots__ = ("derivatives", "position", "velocity", "acceleration", "jerk", "snap")

    def __init__(self, derivatives, position, velocity, acceleration, jerk, snap):
        self.derivatives = derivatives
        self.position, self.velocity, self.acceleration = position, velocity, acceleration
        self.jerk, self.snap = jerk, snap

    def __repr__(self):
        return f"Reference(position={self.position.tolist()}, velocity={self.velocity.tolist()})"


class Controller:
    """Base class of a position controller in Python.

    Subclasses implement step() and, if they hold state, reset(). Class attributes:
      name          the name in traces and tables (default: the class name)
      log_channels  [(name, size, unit, description), ...]: values step() writes into
                    self.log[name] at every tick; they become /controller/<name> in the trace.

    The law flies where a built-in law flies when it is sampled: controller.mode: sampled
    (step() once per tick at controller.rate, dt = 1 / rate, the command held in between) or
    the SITL replica with sitl.code.enabled: false (dt the time since the previous call). The
    object is the law's state: reset() is called at switch-on, so one instance can fly many
    runs one after another (not at the same time).
    """

    name = None
    log_channels = ()

    def __init__(self):
        self.log = {}

    def reset(self):
        """Called at switch-on, before the first step(): reset integrators and filters."""

    def step(self, t, state, reference, dt):
        """One tick: returns (collective u [N] along -b3, torques tau [N m] in B, 3 numbers).

        t [s]; state a State; reference a Reference; dt [s] the period since the last tick.
        """
        raise NotImplementedError(f"{type(self).__name__}.step(t, state, reference, dt)")

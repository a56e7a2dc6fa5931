"""The closed loop at the control rate: sensor → observer → controllers → robot → ball.

Plant and control laws meet only through signals. Every tick k (period Δt,
1 kHz by default):

1. the sensor samples the contact wrench of the current state and adds its
   noise (:mod:`sim.sensor`);
2. the observer (:class:`controllers.observer.BallObserver`) turns the
   wrench and the hand's pose into a ball estimate;
3. the lateral laws (:mod:`controllers.lateral`) take the filtered estimate
   (or, only if asked for, the true ball state: the *oracle*) and the
   set-point and give the hand's target pose for the next tick: the finger
   middle above the ball at the vertical trajectory's height, the yaw on
   the ball's azimuth, the two tilts;
4. the robot, an ideal velocity source, moves the hand from its current
   pose and velocity to the target ones along a cubic per coordinate (the
   command is held over the tick: the hand follows the commanded pose
   exactly at every tick and moves smoothly in between);
5. the ball is integrated over the tick with every contact switch located
   (:mod:`sim.integrator`).

The control laws are written with CasADi operations and are traced once into
one graph with the plant. The graph of ``chunk`` ticks is compiled to C and
cached (:mod:`sim.compiled`); its parameters (ball, observer tuning and
filters, gains, flags) are inputs, so one library serves every parameter
set. Python runs once per chunk: it feeds the noise, the set-points and the
trajectory samples, stores the log and checks whether the ball is lost.
"""

from __future__ import annotations

import copy
import sys
from dataclasses import dataclass, fields
from functools import cached_property, lru_cache
from typing import Callable

import casadi as ca
import numpy as np

import controllers.filters
import controllers.hand_pose
import controllers.lateral
import controllers.observer
import sim.ball
import sim.contact
import sim.events
import sim.hand
import sim.integrator
import sim.sensor
from controllers.hand_pose import euler_rotation
from controllers.lateral import LateralGains, TiltController, ball_polar, hand_coordinates, wrap_angle
from controllers.observer import OBSERVER_OUTPUTS, BallObserver, ObserverModel, ObserverSettings
from sim.ball import BALL_KEYS, STATE_SIZE, ball_parameter_vector, ball_symbols
from sim.compiled import compile_functions, source_digest
from sim.contact import finger_stiffness, hunt_crossley_force
from sim.fastcall import BufferedFunction
from sim.hand import HandPose
from sim.integrator import FULL_STATE, WRENCH_IMPULSE, BallIntegrator, IntegratorSettings
from sim.parameters import ParameterSet
from sim.sensor import contact_wrench

__all__ = ["ClosedLoop", "LoopConfig", "LOG_FIELDS", "LoopLog"]

SEGMENTS = IntegratorSettings().segments
#: The per-tick log (at the tick's end time), field name and size, in order.
LOG_FIELDS = (
    ("ball_state", STATE_SIZE), ("energy", 2), ("mode", 1), ("status", 1),
    ("hand_coordinates", 6), ("hand_rates", 6),
    *OBSERVER_OUTPUTS,
    ("wrench", 6), ("measured_wrench", 6), ("hand_force", 3), ("floor_force", 3),
    ("tilt", 2), ("setpoint_error", 2),
    ("event_times", SEGMENTS), ("event_codes", SEGMENTS),
    ("peak_floor_force", 1), ("peak_hand_force", 1), ("max_height", 1),
)
LOG_SIZE = sum(n for _, n in LOG_FIELDS)
#: Per-tick inputs: noise (6), set-point (d, φ), trajectory (z_H, dz_H/dt) now and
#: next, the set-point's rate (ḋ, φ̇) and its mean horizontal velocity over the
#: coming hand period (v_x, v_y).
INPUT_SIZE = 16


@lru_cache(maxsize=None)
def log_slices() -> dict[str, slice]:
    """Field name → its columns in a log row (one dict, shared: do not modify)."""
    out, k = {}, 0
    for name, n in LOG_FIELDS:
        out[name] = slice(k, k + n)
        k += n
    return out


@dataclass
class LoopConfig:
    """What one run of the loop uses besides the parameter set.

    Attributes
    ----------
    lateral : whether the lateral following and tilt laws act (else the hand
        keeps its horizontal pose ``fixed_pose`` = (x, y, ψ) and stays level).
    oracle : feed the controllers the true ball state instead of the estimate.
    fixed_pose : (x_E [m], y_E [m], ψ [rad]) of the hand when ``lateral`` is
        off; its ψ is also the plane's azimuth with ``planar``.
    planar : keep the hand in the vertical plane of azimuth ψ (yaw held, no
        θ2 tilt, the estimate projected on the plane), so that a ball started
        in that plane stays there: the 3-DoF planar ball.
    """

    lateral: bool = True
    oracle: bool = False
    fixed_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    planar: bool = False


@dataclass
class LoopLog:
    """The record of a run: the log rows (ticks × :data:`LOG_SIZE`) at the
    times ``time`` (the first row is the initial state). ``log[name]`` is the
    block of columns of one field of :data:`LOG_FIELDS`."""

    time: np.ndarray
    """(n,) times of the rows [s]: 0 for the initial state, then the end of each tick."""
    rows: np.ndarray
    """(n, :data:`LOG_SIZE`) log rows, the fields of :data:`LOG_FIELDS` side by side."""

    def __getitem__(self, name: str) -> np.ndarray:
        return self.rows[:, log_slices()[name]]


def _observer_for(params: ParameterSet, dt: float) -> BallObserver:
    o, h = params.observer, params.hand
    settings = ObserverSettings(**{f.name: getattr(o, f.name) for f in fields(ObserverSettings)})
    # c_H: K_H(l)·l³, the beam constant of eq. 12-14.
    constant = finger_stiffness(h.fingers, h.youngs_modulus, h.finger_width, h.finger_thickness, 1.0)
    # What the observer believes of the ball and the floor: the plant's values
    # unless a model error is asked for (observer.model_*_scale).
    model = ObserverModel(params.ball.mass * o.model_mass_scale, params.ball.radius,
                          params.ball.inertia_factor, params.gravity, float(constant),
                          h.plane_offset, h.finger_length,
                          params.floor.stiffness * o.model_floor_stiffness_scale,
                          params.floor.damping * o.model_floor_damping_scale,
                          params.sensor.force_noise, params.sensor.torque_noise, dt)
    return BallObserver.design(settings, model, hunt_crossley_force)


def _gains(params: ParameterSet) -> LateralGains:
    lat = params.lateral
    return LateralGains(lat.kp_distance, lat.ki_distance, lat.kd_distance, lat.kp_azimuth,
                        lat.ki_azimuth, lat.kd_azimuth, lat.max_tilt, lat.tilt_per_speed)


class ClosedLoop:
    """The compiled closed loop for one observer structure.

    Parameters
    ----------
    params : ParameterSet
        The parameter set (values enter as inputs; only the observer's
        centre direction shapes the graph, and ``sensor.rate`` sets Δt).
    chunk : int, optional
        Ticks per call of the compiled function.
    settings : IntegratorSettings, optional
        Numerical settings of the ball's tick integrator.
    """

    def __init__(self, params: ParameterSet, chunk: int = 50,
                 settings: IntegratorSettings = IntegratorSettings()):
        self.params = params
        self.chunk = chunk
        self.settings = settings
        self.dt = 1.0 / params.sensor.rate
        self.observer = _observer_for(params, self.dt)
        self.tilt = TiltController(_gains(params))
        self.integrator = BallIntegrator(settings)

    def with_parameters(self, params: ParameterSet) -> "ClosedLoop":
        """This loop, its compiled functions shared, for other values of a
        parameter set with the same centre direction and control rate.

        Parameters
        ----------
        params : ParameterSet
            The new values; ``observer.centre_direction`` and ``sensor.rate``
            must equal this loop's (not checked here: :func:`sim.scenarios.closed_loop_for`
            keys its cache on them).
        """
        self._buffered()  # compile (or load) once, before the copy shares it
        other = copy.copy(self)
        other.params = params
        other.observer = _observer_for(params, self.dt)
        other.tilt = TiltController(_gains(params))
        return other

    # --- sizes and vectors ------------------------------------------------

    @property
    def acc_size(self) -> int:
        """Length of the loop state: ball state with quadratures (:data:`FULL_STATE`),
        contact mode, hand coordinates (6) and rates (6), the wrench sample (6),
        the observer's state and the tilt laws' state."""
        return FULL_STATE + 1 + 12 + 6 + self.observer.state_size + TiltController.state_size

    def config_vector(self, config: LoopConfig) -> np.ndarray:
        """The constant inputs: ball parameters, observer, gains, geometry, flags.

        Parameters
        ----------
        config : LoopConfig
            The run's flags and fixed hand pose.

        Returns
        -------
        numpy.ndarray
            :data:`sim.ball.BALL_KEYS` values, the observer's parameter vector,
            the tilt gains, then (δ1 [m], Δ [m], Δt [s], lateral, oracle,
            planar) and the fixed pose (x_E [m], y_E [m], ψ [rad]).
        """
        h = self.params.hand
        return np.concatenate([
            ball_parameter_vector(self.params), self.observer.parameter_vector(),
            self.tilt.parameter_vector(),
            [h.plane_offset, h.finger_middle_offset, self.dt, float(config.lateral),
             float(config.oracle), float(config.planar)],
            np.asarray(config.fixed_pose, dtype=float)])

    # --- the graph --------------------------------------------------------

    def _tick_function(self) -> ca.Function:
        n_ball = len(BALL_KEYS)
        n_obs = len(self.observer.parameter_vector())
        n_gain = len(self.tilt.parameter_vector())
        n_config = n_ball + n_obs + n_gain + 6 + 3
        acc = ca.MX.sym("acc", self.acc_size)
        u = ca.MX.sym("u", INPUT_SIZE)
        config = ca.MX.sym("config", n_config)
        # The control side is traced on SX and embedded as one function.
        control = self._control_function(n_config)
        plant_in, control_log, hand_next = control(acc, u, config)
        plant_out = self.integrator.tick(plant_in)
        after = self._after_tick_function(n_config)
        new_acc, log = after(acc, plant_out, control_log, hand_next, config)
        return ca.Function("closed_loop_tick", [acc, u, config], [new_acc, log])

    def _split_acc(self, acc):
        k = 0
        out = {}
        for name, n in (("y", FULL_STATE), ("mode", 1), ("hand", 6), ("hand_rate", 6),
                        ("wrench", 6), ("observer", self.observer.state_size),
                        ("tilt", TiltController.state_size)):
            out[name] = acc[k:k + n]
            k += n
        return out

    def _split_config(self, config):
        n_ball = len(BALL_KEYS)
        n_obs = len(self.observer.parameter_vector())
        n_gain = len(self.tilt.parameter_vector())
        k = 0
        p = config[k:k + n_ball]
        k += n_ball
        obs = config[k:k + n_obs]
        k += n_obs
        gains = config[k:k + n_gain]
        k += n_gain
        rest = config[k:]
        return p, obs, gains, rest

    def _control_function(self, n_config: int) -> ca.Function:
        """Sensor, observer and controllers of one tick (SX)."""
        acc = ca.SX.sym("acc", self.acc_size)
        u = ca.SX.sym("u", INPUT_SIZE)
        config = ca.SX.sym("config", n_config)
        a = self._split_acc(acc)
        p, obs_p, gain_p, rest = self._split_config(config)
        plane_offset, middle_offset, dt, lateral_on, oracle, planar = (rest[i] for i in range(6))
        fixed = rest[6:9]
        observer = self.observer.symbolic(obs_p)
        tilt = TiltController.symbolic(gain_p)
        noise, setpoint = u[0:6], u[6:8]
        z_now, z_next, zdot_next = u[8], u[10], u[11]
        setpoint_rate = u[12:14]
        setpoint_velocity = u[14:16]
        measured = a["wrench"] + noise
        hand, hand_rate = a["hand"], a["hand_rate"]
        obs_state, obs_out = observer.step(a["observer"], measured, hand, hand_rate)
        est_p, est_v = obs_out[6:9], obs_out[9:12]  # filtered estimate
        ball_p = a["y"][0:3]
        ball_v = a["y"][3:6]
        use_p = ca.if_else(oracle, ball_p, est_p)
        use_v = ca.if_else(oracle, ball_v, est_v)
        # Planar: the estimate projected on the plane of azimuth ψ0.
        radial = ca.vertcat(-ca.sin(fixed[2]), ca.cos(fixed[2]), 0)
        flat_p = ca.vertcat(ca.dot(use_p[0:2], radial[0:2]) * radial[0:2], use_p[2])
        flat_v = ca.vertcat(ca.dot(use_v[0:2], radial[0:2]) * radial[0:2], use_v[2])
        use_p = ca.if_else(planar, flat_p, use_p)
        use_v = ca.if_else(planar, flat_v, use_v)
        tilt_state, angles, errors = tilt.step(a["tilt"], use_p, use_v, setpoint, dt,
                                                 setpoint_rate, setpoint_velocity)
        angles = ca.vertcat(angles[0], angles[1] * (1 - planar))
        _, phi, _, _ = ball_polar(use_p, use_v)
        psi = hand[3] + wrap_angle(phi - hand[3])  # continuous yaw
        psi = ca.if_else(planar, fixed[2], psi)
        follow = hand_coordinates(use_p[0:2], z_next, psi, angles[0], angles[1], plane_offset,
                                  middle_offset)
        # While the ball is in the hand (as the wrench says) the lateral pose is
        # held: moving the fingers under a sticking ball would drag it, and the
        # tilt laws would react to their own drag within the contact.
        in_hand = obs_out[12]
        rot_now = euler_rotation(hand[3], hand[4], hand[5])
        held = hand_coordinates(hand[0:2] + plane_offset * (-rot_now[0:2, 2])
                                + middle_offset * rot_now[0:2, 1], z_next, hand[3], hand[4],
                                hand[5], plane_offset, middle_offset)
        follow = ca.if_else(in_hand, held, follow)
        tilt_state = ca.if_else(in_hand, a["tilt"], tilt_state)
        angles = ca.if_else(in_hand, hand[4:6], angles)
        level = ca.vertcat(fixed[0], fixed[1], z_next + plane_offset, fixed[2], 0, 0)
        target = ca.if_else(lateral_on, follow, level)
        tilt_state = ca.if_else(lateral_on, tilt_state, a["tilt"])
        angles = angles * lateral_on
        # Target rates: the trajectory's exact vertical rate plus finite
        # differences of everything the lateral laws add.
        target_rate = (target - hand) / dt
        offset_now = hand[2] - z_now
        offset_next = target[2] - z_next
        target_rate[2] = zdot_next + (offset_next - offset_now) / dt
        coefficients = []
        for i in range(6):
            p0, p1, d0, d1 = hand[i], target[i], hand_rate[i], target_rate[i]
            coefficients += [p0, d0, (3 * (p1 - p0) / dt - 2 * d0 - d1) / dt,
                             (2 * (p0 - p1) / dt + d0 + d1) / (dt * dt)]
        # The wrench's integral starts afresh each tick (the sensor's mean).
        y_in = ca.vertcat(a["y"][0:WRENCH_IMPULSE.start], ca.DM.zeros(6))
        plant_in = ca.vertcat(y_in, a["mode"], dt, *coefficients, p)
        control_log = ca.vertcat(obs_out, measured, angles, errors, obs_state, tilt_state)
        hand_next = ca.vertcat(target, target_rate)
        return ca.Function("control", [acc, u, config], [plant_in, control_log, hand_next])

    def _after_tick_function(self, n_config: int) -> ca.Function:
        """New loop state and the log row after the plant's tick (SX)."""
        acc = ca.SX.sym("acc", self.acc_size)
        plant_out = ca.SX.sym("plant", self.integrator.tick_output_size)
        n_log = sum(n for _, n in OBSERVER_OUTPUTS) + 6 + 2 + 2 + self.observer.state_size + \
            TiltController.state_size
        control_log = ca.SX.sym("control_log", n_log)
        hand_next = ca.SX.sym("hand_next", 12)
        config = ca.SX.sym("config", n_config)
        p, _, _, _ = self._split_config(config)
        sym = ball_symbols(p)
        n = FULL_STATE
        y, mode, status = plant_out[0:n], plant_out[n], plant_out[n + 1]
        times = plant_out[n + 2:n + 2 + SEGMENTS]
        codes = plant_out[n + 2 + SEGMENTS:n + 2 + 2 * SEGMENTS]
        peaks = plant_out[n + 2 + 2 * SEGMENTS:]
        hand_pose = HandPose.from_coordinates(hand_next[0:6], hand_next[6:12])
        floor_on = (mode == 1) + (mode == 3)
        hand_on = mode >= 2
        _, hand_force, floor_force = contact_wrench(y[0:STATE_SIZE], hand_pose, sym,
                                                    floor_on, hand_on)
        # The sensor's sample: the mean wrench over the tick just integrated.
        dt = config[len(BALL_KEYS) + len(self.observer.parameter_vector())
                    + len(self.tilt.parameter_vector()) + 2]
        wrench = y[WRENCH_IMPULSE] / dt
        k = sum(n_ for _, n_ in OBSERVER_OUTPUTS)
        obs_out = control_log[0:k]
        measured = control_log[k:k + 6]
        angles = control_log[k + 6:k + 8]
        errors = control_log[k + 8:k + 10]
        obs_state = control_log[k + 10:k + 10 + self.observer.state_size]
        tilt_state = control_log[k + 10 + self.observer.state_size:]
        new_acc = ca.vertcat(y, mode, hand_next, wrench, obs_state, tilt_state)
        log = ca.vertcat(y[0:STATE_SIZE], y[STATE_SIZE:STATE_SIZE + 2], mode, status, hand_next, obs_out,
                         wrench, measured, hand_force, floor_force, angles, errors, times, codes,
                         peaks)
        return ca.Function("after_tick", [acc, plant_out, control_log, hand_next, config],
                           [new_acc, log])

    def _chunk_function(self) -> ca.Function:
        tick = self._tick_function()
        acc = ca.MX.sym("acc", self.acc_size)
        inputs = ca.MX.sym("inputs", INPUT_SIZE, self.chunk)
        config = ca.MX.sym("config", tick.size1_in(2))
        logs = []
        state = acc
        for k in range(self.chunk):
            state, log = tick(state, inputs[:, k], config)
            logs.append(log)
        return ca.Function("closed_loop_chunk", [acc, inputs, config],
                           [state, ca.horzcat(*logs)])

    def _initial_wrench_function(self) -> ca.Function:
        y = ca.SX.sym("y", STATE_SIZE)
        mode = ca.SX.sym("mode")
        hand = ca.SX.sym("hand", 12)
        p = ca.SX.sym("p", len(BALL_KEYS))
        pose = HandPose.from_coordinates(hand[0:6], hand[6:12])
        wrench, hand_force, floor_force = contact_wrench(y, pose, ball_symbols(p),
                                                         (mode == 1) + (mode == 3), mode >= 2)
        return ca.Function("initial_wrench", [y, mode, hand, p], [wrench, hand_force, floor_force])

    @cached_property
    def functions(self) -> dict[str, ca.Function]:
        """The chunk and the initial-wrench functions, compiled when possible."""
        names = ["closed_loop_chunk", "initial_wrench"]
        # Everything that shapes the traced graph is part of the recipe.
        sources = source_digest(sim.contact, sim.ball, sim.hand, sim.integrator, sim.events,
                                sim.sensor, sys.modules[__name__], controllers.observer,
                                controllers.lateral, controllers.filters, controllers.hand_pose)
        recipe = "|".join([sources,
                           repr(self.settings), str(self.chunk),
                           self.observer.settings.centre_direction])

        def build():
            return [self._chunk_function(), self._initial_wrench_function()]

        compiled = compile_functions(names, build, "closed-loop", recipe)
        if compiled is not None:
            return compiled
        built = build()
        return dict(zip(names, built))

    # --- running ------------------------------------------------------------

    def _buffered(self) -> BufferedFunction:
        if getattr(self, "_buffered_chunk", None) is None:
            self._buffered_chunk = BufferedFunction(self.functions["closed_loop_chunk"])
        return self._buffered_chunk

    def initial_wrench(self, y, mode, hand, p):
        """The contact wrench at the start of a run (before the first tick).

        Parameters
        ----------
        y : array_like
            Ball state (:data:`sim.ball.STATE_SIZE` = 17).
        mode : float
            Contact mode: 0 flight, 1 floor, 2 fingers, 3 both.
        hand : array_like
            The six hand coordinates (x, y, z [m], ψ, θ1, θ2 [rad]) and their rates.
        p : array_like
            Ball parameter vector (:data:`sim.ball.BALL_KEYS`).

        Returns
        -------
        list of numpy.ndarray
            The wrench on the hand at the {EE} origin in the hand frame (6) [N, N·m],
            the finger force on the ball in the hand frame (3) [N] and the floor
            force on the ball (3) [N] (:func:`sim.sensor.contact_wrench`).
        """
        fn = self.functions["initial_wrench"]
        out = fn(y, mode, hand, p)
        return [np.array(o).ravel() for o in out]

    def run(self, acc0: np.ndarray, inputs: np.ndarray, config: np.ndarray,
            stop: Callable[[np.ndarray, np.ndarray], tuple[int, str] | None] | None = None,
            progress=None) -> tuple[np.ndarray, np.ndarray, tuple[int, str] | None]:
        """Run the loop over ``inputs`` (ticks × :data:`INPUT_SIZE`).

        ``stop(rows, tick0)`` inspects each chunk's log rows and returns
        (tick index, reason) to end the run there, or None. Returns
        (final loop state, log rows, stop or None).

        Parameters
        ----------
        acc0 : numpy.ndarray
            Initial loop state (:attr:`acc_size`).
        inputs : numpy.ndarray
            (ticks, :data:`INPUT_SIZE`) per-tick inputs: sensor noise (6), set-point
            (d_B,des [m], φ_B,des [rad]), z_H [m] and dz_H/dt [m/s] at the tick's
            start and end, the set-point's rate [m/s, rad/s], its mean horizontal
            velocity over the coming hand period (v_x, v_y) [m/s]. A last partial chunk
            is padded with the last row.
        config : numpy.ndarray
            The constant inputs (:meth:`config_vector`).
        stop : callable, optional
            ``stop(rows, tick0)`` as above, called after every chunk; ``tick0`` is
            the index of the chunk's first tick.
        progress : callable, optional
            Called after every chunk with the number of ticks done.

        Returns
        -------
        acc : numpy.ndarray
            The loop state after the last chunk evaluated (whole chunks: it can lie
            past the last tick of the log).
        rows : numpy.ndarray
            (ticks done, :data:`LOG_SIZE`) log rows, up to and including a stop.
        ended : tuple of (int, str) or None
            What ``stop`` returned, or None.
        """
        fn = self._buffered()
        n = inputs.shape[0]
        chunks = -(-n // self.chunk)
        padded = np.zeros((chunks * self.chunk, INPUT_SIZE))
        padded[:n] = inputs
        if n < padded.shape[0]:
            padded[n:] = inputs[-1]
        rows = np.empty((chunks * self.chunk, LOG_SIZE))
        acc = np.asarray(acc0, dtype=float)
        ended = None
        done = 0
        for c in range(chunks):
            # (chunk, INPUT_SIZE) in C order is CasADi's column-major matrix.
            fn.inputs[0][:] = acc
            fn.inputs[1][:] = padded[c * self.chunk:(c + 1) * self.chunk].ravel()
            fn.inputs[2][:] = config
            acc_out, log = fn()
            acc = acc_out.copy()
            rows[c * self.chunk:(c + 1) * self.chunk] = log.reshape(self.chunk, LOG_SIZE)
            done = min((c + 1) * self.chunk, n)
            if progress is not None:
                progress(done)
            if stop is not None:
                ended = stop(rows[c * self.chunk:done], c * self.chunk)
                if ended is not None:
                    done = ended[0] + 1
                    break
        return acc, rows[:done], ended

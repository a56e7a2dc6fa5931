"""The 1-DoF model as it is evaluated: compiled step functions and the hybrid driver.

:class:`VerticalModel` builds the step functions of :mod:`sim.vertical.steps`
once per model structure (reused for every parameter point: parameters are
inputs, not constants), compiles them to C when it can (:mod:`sim.compiled`)
and drives them: :meth:`VerticalModel.integrate` picks the function of the
current contact mode and keeps the record, one call per step;
:meth:`VerticalModel.integrate_batch` advances many starts in lockstep
through the mapped step functions. :func:`model_of` is the model of a
parameter set's trajectory, built once per process.
"""

from __future__ import annotations

import math
from functools import cached_property, lru_cache

import casadi as ca
import numpy as np

import controllers.trajectories
import sim.contact
import sim.contact_metrics
import sim.events
import sim.taylor
from controllers.trajectories import HandTrajectory, trajectory_for
from sim.compiled import compilation_enabled, compile_functions, source_digest
from sim.fastcall import FastFunction, PackedFunction
from sim.parameters import ParameterSet
from sim.vertical import steps
from sim.vertical.records import BatchResult, HybridTrajectory, IntegrationFailure, Segment, Sensitivity
from sim.vertical.steps import (CONTACTS, CONTINUE, FLIGHT_MODE, FLOOR, FLOOR_MODE, FLOOR_SWITCH,
                                HAND, HAND_MODE, HAND_SWITCH, LIMIT, MODE_CONTACTS, MODEL_GETTERS,
                                MODEL_KEYS, PERIOD_INDEX, SUMMARY, StepBuilder, TaylorSettings)

__all__ = ["VerticalModel", "model_of"]


def _batch_sizes(n: int, largest: int) -> list[int]:
    """Chunk sizes (powers of two up to ``largest``) that cover n items."""
    sizes = []
    while n > 0:
        size = largest
        while size // 2 >= n:
            size //= 2
        sizes.append(size)
        n -= min(size, n)
    return sizes


class VerticalModel:
    """Symbolic 1-DoF hybrid model with its event-located integrator.

    The CasADi functions are built on first use and reused for every parameter
    point: parameters are inputs, not constants.

    Parameters
    ----------
    shape : str
        Built-in hand trajectory family (``"paper"`` or ``"sine"``), or a
        :class:`~controllers.trajectories.HandTrajectory`.
    contacts : tuple of str
        The contacts that exist; ``("floor",)`` removes the hand.
    settings : TaylorSettings
        Orders, step lengths and sampling of the integration.
    compile : bool, optional
        Evaluate compiled step functions (default: unless ``DRIBBLE_COMPILE=0``
        or no C compiler is found; see :mod:`sim.compiled`).
    hand_model : {"ideal", "arm"}, optional
        The hand (:data:`sim.vertical.steps.HAND_MODELS`): the ideal velocity
        source (state (z, v)) or the arm's hand behind its impedance (state
        (z, v, e, ė); its parameters :data:`~sim.vertical.steps.ARM_KEYS`
        end the parameter vector).
    """

    def __init__(self, shape: str | HandTrajectory = "paper",
                 contacts: tuple[str, ...] = CONTACTS, settings: TaylorSettings | None = None,
                 compile: bool | None = None, hand_model: str = "ideal"):
        trajectory = trajectory_for(shape) if isinstance(shape, str) else shape
        unknown = set(contacts) - set(CONTACTS)
        if unknown:
            raise ValueError(f"contacts: unknown {sorted(unknown)}; allowed: {CONTACTS}")
        self.enabled = tuple(c in contacts for c in CONTACTS)
        self.settings = settings or TaylorSettings()
        #: The symbolic step functions and signals.
        self.steps = StepBuilder(trajectory, self.enabled, self.settings, hand_model)
        self.trajectory = trajectory
        self.hand_model = hand_model
        self.n_p = self.steps.n_p
        #: Length of the state: 2 (z, v), or 4 (z, v, e, ė) with the arm's hand.
        self.n_x = self.steps.n_x
        self._head = self.n_x + 2 + self.n_p  # packed step input: x, t, limit (in periods), p
        self.compile = compilation_enabled() if compile is None else bool(compile)
        self._coefficient_length = self.steps.coefficient_length
        self._aux_sx = self.steps.signal_function()
        self._aux = FastFunction(self._aux_sx)
        self._aux_maps: dict[int, FastFunction] = {}
        self._stiffness = FastFunction(self.steps.stiffness_function())

    def columns(self, jacobian: str | None) -> int:
        """Columns of the chained Jacobian of a derivative variant.

        Parameters
        ----------
        jacobian : {None, "state", "parameters"}
            0 columns, 3 (x0, t0), or 3 + n_p (x0, t0, p).
        """
        return self.steps.columns(jacobian)

    def step_function(self, mode: int, jacobian: str | None = None, dense: bool = False) -> ca.Function:
        """The symbolic step function of a mode (:meth:`StepBuilder.step_function`).

        Parameters
        ----------
        mode : int
            Integration mode: 0 flight, 1 floor contact, 2 hand contact.
        jacobian : {None, "state", "parameters"}, optional
            Derivative variant: none, with respect to (x0, t0), or also to p.
        dense : bool, optional
            Also output the step's duration, polynomials and :data:`SUMMARY`.
        """
        return self.steps.step_function(mode, jacobian, dense)

    #: Step-function variants compiled together: those every map evaluation
    #: uses, and those needed once per orbit (metrics, parameter derivatives).
    _COMPILE_GROUPS = {"core": ((None, False), ("state", False)),
                       "dense": ((None, True), ("state", True)),
                       "parameters": (("parameters", False), ("parameters", True))}

    @lru_cache(maxsize=None)
    def _compiled_group(self, group: str) -> dict | None:
        if not self.compile:
            return None
        variants = [(mode, jac, dense) for mode in range(3)
                    for jac, dense in self._COMPILE_GROUPS[group]]
        # Everything that shapes the symbolic functions is part of the recipe.
        sources = source_digest(steps, sim.taylor, sim.events, sim.contact, sim.contact_metrics,
                                controllers.trajectories)
        identity = self.trajectory.template_identity()
        recipe = f"{sources}|{identity}|{self.enabled}|{self.settings}|{self.hand_model}|{group}"
        label = (f"vertical-{identity}{'' if self.enabled[HAND] else '-nohand'}"
                 f"{'-arm' if self.steps.arm else ''}-{group}")
        return compile_functions([self.steps.function_name(*v) for v in variants],
                                 lambda: [self.step_function(*v) for v in variants], label, recipe)

    def evaluator(self, mode: int, jacobian: str | None = None, dense: bool = False) -> ca.Function:
        """The step function as it is evaluated: compiled when possible
        (:mod:`sim.compiled`), else in CasADi's virtual machine; ``mode``,
        ``jacobian`` and ``dense`` as in :meth:`step_function`."""
        group = next(g for g, variants in self._COMPILE_GROUPS.items()
                     if (jacobian, dense) in variants)
        compiled = self._compiled_group(group)
        if compiled is None:
            return self.step_function(mode, jacobian, dense)
        return compiled[self.steps.function_name(mode, jacobian, dense)]

    @lru_cache(maxsize=None)
    def _packed(self, mode: int, jacobian: str | None, dense: bool,
                batch: int | None = None) -> PackedFunction:
        return PackedFunction(self.evaluator(mode, jacobian, dense), batch)

    # --- numeric helpers --------------------------------------------------

    def parameter_vector(self, params: ParameterSet) -> np.ndarray:
        """The parameter vector p of a set: the values of :data:`MODEL_KEYS`, then
        the data of its trajectory (the coefficients of a trajectory file),
        then, with the arm's hand, Λ_z, K_z and D_z of the arm at the set's task
        pose (:func:`sim.robot.lwr.vertical_impedance`).

        Parameters
        ----------
        params : ParameterSet
            The parameter set; its trajectory must be of this model's kind
            (same number of data values), else ``ValueError``.
        """
        values = np.array([float(get(params)) for get in MODEL_GETTERS])
        arm = np.zeros(0)
        if self.steps.arm:
            from sim.robot.lwr import vertical_impedance

            arm = vertical_impedance(params).values()
        if not self.trajectory.data_size:
            return np.concatenate([values, arm])
        data = params.trajectory.loaded_file().trajectory.data() \
            if params.trajectory.shape == "file" else self.trajectory.data()
        if data.size != self.trajectory.data_size:
            raise ValueError(f"the trajectory of the parameter set has {data.size} data values, "
                             f"this model takes {self.trajectory.data_size}")
        return np.concatenate([values, data, arm])

    def signals(self, times: np.ndarray, states: np.ndarray, p: np.ndarray) -> dict:
        """Contact forces and hand motion on a time grid.

        Returns a dict of arrays: ``floor_force`` F_F [N] (upward),
        ``hand_force`` F_H [N] (negative: pushes down), ``hand_height`` z_H [m],
        ``hand_velocity`` dz_H/dt [m/s], ``floor_penetration`` and
        ``hand_penetration`` [m].

        Parameters
        ----------
        times : numpy.ndarray
            (n,) sample times [s].
        states : numpy.ndarray
            (2, n) ball states (z [m], v [m/s]) at those times; the hand signals
            do not depend on them.
        p : numpy.ndarray
            Parameter vector (:meth:`parameter_vector`).
        """
        times = np.asarray(times, dtype=float)
        aux = self._aux_on(times.size)(states[:self.n_x], times, p)
        in_floor = (aux[0] > 0) & self.enabled[0]
        in_hand = (aux[1] > 0) & self.enabled[1]
        return {
            "floor_penetration": aux[0],
            "hand_penetration": aux[1],
            "floor_force": np.where(in_floor, aux[4], 0.0),
            "hand_force": np.where(in_hand, aux[5], 0.0),
            "hand_height": aux[6],
            "hand_velocity": aux[7],
        }

    def hand_penetration_at(self, x: np.ndarray, t: float, p: np.ndarray) -> tuple[float, float]:
        """δ_H = z + r − z_H(t) [m] and its rate dδ_H/dt [m/s] at one state and time.

        Parameters
        ----------
        x : numpy.ndarray
            Ball state (z [m], v [m/s]).
        t : float
            Time [s].
        p : numpy.ndarray
            Parameter vector (:meth:`parameter_vector`).
        """
        aux = self._aux(x, t, p)
        return aux[1], aux[3]

    def hand_motion(self, times: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """z_H [m], dz_H/dt [m/s] and d²z_H/dt² [m/s²] at the given times [s].

        Parameters
        ----------
        times : numpy.ndarray
            Sample times [s] (flattened).
        p : numpy.ndarray
            Parameter vector (:meth:`parameter_vector`).
        """
        times = np.asarray(times, dtype=float).ravel()
        motion = self.steps.hand_motion_function.map(times.size)
        return tuple(np.array(v).ravel() for v in motion(times.reshape(1, -1), p))

    def _aux_on(self, size: int) -> FastFunction:
        """The auxiliary signals mapped over ``size`` samples (cached per size)."""
        if size not in self._aux_maps:
            self._aux_maps[size] = FastFunction(self._aux_sx.map("aux_map", "serial", size, [2],
                                                                 []))
        return self._aux_maps[size]

    def stiffnesses(self, p: np.ndarray) -> np.ndarray:
        """(K_F, K_H) [N/m] at the parameter vector p."""
        return self._stiffness(p)[:2]

    def contact_constants(self, p: np.ndarray) -> tuple[float, float, float]:
        """(K_F [N/m], K_H [N/m], D_F [N·s/m²]) at the parameter vector p."""
        k_floor, k_hand, d_floor = self._stiffness(p)
        return float(k_floor), float(k_hand), float(d_floor)

    @cached_property
    def _breakpoint_offsets(self) -> np.ndarray:
        """Breakpoint phases of this and the next cycle, as fractions of T."""
        base = np.array(sorted(set(self.trajectory.breakpoints) | {0.0}))
        return np.concatenate([base, base + 1.0, [2.0]])

    def _next_breakpoint(self, t: float, period: float) -> float:
        """Smallest breakpoint strictly after t, in periods."""
        c = t / period
        base = math.floor(c)
        for b in self._breakpoint_offsets:
            if base + b > c + 1e-12:
                return base + b
        return base + 2.0  # pragma: no cover - the offsets reach 2

    def next_breakpoints(self, t: np.ndarray, period: float) -> np.ndarray:
        """:meth:`_next_breakpoint` for an array of times: the smallest breakpoint
        of the hand trajectory strictly after each time, in periods.

        Parameters
        ----------
        t : numpy.ndarray
            (n,) times [s].
        period : float
            T, the trajectory's period [s].
        """
        c = np.asarray(t) / period
        cand = np.floor(c)[:, None] + self._breakpoint_offsets[None, :]
        cand[cand <= c[:, None] + 1e-12] = np.inf
        return cand.min(axis=1)

    def initial_mode(self, x: np.ndarray, t: float, p: np.ndarray) -> int:
        """Integration mode at a start state (a contact on its boundary counts
        as active when the ball moves into it).

        Parameters
        ----------
        x : numpy.ndarray
            Start state (z [m], v [m/s]).
        t : float
            Start time [s].
        p : numpy.ndarray
            Parameter vector (:meth:`parameter_vector`).

        Returns
        -------
        int
            0 flight, 1 floor contact, 2 hand contact.

        Raises
        ------
        IntegrationFailure
            If both contacts are active, or the ball is inside the floor moving
            up at v ≥ K_F/D_F (where the floor force is clamped to zero).
        """
        aux = self._aux(x, t, p)
        active = []
        for c in (FLOOR, HAND):
            pen, rate = aux[c], aux[2 + c]
            active.append(bool((pen > 0 or (pen == 0 and rate > 0)) and self.enabled[c]))
        if active[FLOOR] and active[HAND]:
            raise IntegrationFailure("the ball touches the floor and the hand at once")
        if active[FLOOR]:
            k_floor, _, d_floor = self.contact_constants(p)
            if d_floor > 0 and x[1] >= k_floor / d_floor:
                raise IntegrationFailure(
                    f"start state inside the floor moving up at v = {x[1]:.4g} m/s >= K_F/D_F "
                    f"= {k_floor / d_floor:.4g} m/s, where the Hunt-Crossley force is clamped "
                    "to zero; such a state is not reached from any touchdown")
            return FLOOR_MODE
        return HAND_MODE if active[HAND] else FLIGHT_MODE

    def floor_bounce(self, speed: float, p: np.ndarray) -> tuple[float, float]:
        """One floor contact entered at ``speed`` [m/s]: its duration [s] and the
        lift-off speed [m/s] (the contact is autonomous: nothing else matters).

        Parameters
        ----------
        speed : float
            Touchdown speed; only its magnitude is used (the ball moves down) [m/s].
        p : numpy.ndarray
            Parameter vector (:meth:`parameter_vector`).
        """
        p = np.asarray(p, dtype=float)
        r = p[MODEL_KEYS.index("ball.radius")]
        k_floor = self.contact_constants(p)[0]
        mass = p[MODEL_KEYS.index("ball.mass")]
        # The contact lasts about half a period of the floor spring; stop well after.
        bound = 4 * math.pi * math.sqrt(mass / k_floor)
        traj = self.integrate([r, -abs(speed)], 0.0, p, t_end=bound, dense=True)
        for seg in traj.segments:
            if seg.end == "event" and seg.mode[FLOOR]:
                return seg.t0 + seg.duration, float(seg.x1[1])
        raise IntegrationFailure(f"the floor contact entered at {speed:.4g} m/s did not end "
                                 f"within {bound:.3g} s")

    # --- integration ------------------------------------------------------

    def integrate(self, x0, t0: float, p: np.ndarray, *, t_end: float | None = None,
                  periods: float | None = None, floor_entries: int | None = None,
                  t_max: float | None = None, jacobian: str | None = None,
                  dense: bool = False, max_steps: int = 20000) -> HybridTrajectory:
        """Integrate the hybrid model with every contact switch located.

        Parameters
        ----------
        x0 : (z, v) at ``t0``.
        t0 : start time [s].
        p : parameter vector (:data:`MODEL_KEYS`).
        t_end : stop at this time [s]; or ``periods``: stop at ``periods·T``
            exactly (how the stroboscopic map stops at kT, so that its
            derivative with respect to T is exact).
        floor_entries : alternatively, stop at the n-th floor touchdown.
        t_max : with ``floor_entries``, give up after this time [s].
        jacobian : None, ``"state"`` (derivatives with respect to x0 and t0) or
            ``"parameters"`` (also with respect to p).
        dense : keep every step with its polynomial (for metrics and plots).
        max_steps : the most steps taken before giving up.

        Raises
        ------
        IntegrationFailure
            If ``floor_entries`` touchdowns do not happen before ``t_max``, or the
            step budget is exhausted, or the state becomes non-finite.
        """
        if sum(a is not None for a in (t_end, periods, floor_entries)) != 1:
            raise ValueError("give exactly one of t_end, periods and floor_entries")
        p = np.asarray(p, dtype=float)
        period = float(p[PERIOD_INDEX])
        if floor_entries is not None:
            if t_max is None:
                raise ValueError("floor_entries needs t_max")
            stop = t_max / period
        else:
            stop = periods if periods is not None else t_end / period
        cols = self.columns(jacobian)
        head, nx = self._head, self.n_x
        fns = [self._packed(mode, jacobian, dense) for mode in range(3)]
        for fn in fns:
            fn.input[nx + 2:head] = p
        x = self._start_state(x0)
        t = float(t0)
        mode = self.initial_mode(x, t, p)
        start_mode = MODE_CONTACTS[mode]
        rows = nx + 1
        jac = np.eye(rows, cols).ravel(order="F") if cols else None
        events: list[tuple[float, int, bool]] = []
        contact_time = [0.0, 0.0]
        segments: list[Segment] | None = [] if dense else None
        touchdowns = 0
        n_jac = rows * cols
        pad = self._coefficient_length
        stop_time = stop * period - 4 * math.ulp(stop * period)
        isfinite = math.isfinite
        jac_slice = slice(nx + 2, nx + 2 + n_jac)
        for step in range(max_steps):
            fn = fns[mode]
            buf = fn.input
            buf[0:nx] = x
            buf[nx] = t
            limit = min(stop, self._next_breakpoint(t, period)) if mode == HAND_MODE else stop
            buf[nx + 1] = limit
            if cols:
                buf[head:] = jac
            out = fn()
            x1, t1, code = out[0:nx].copy(), float(out[nx]), int(out[nx + 1])
            if not (np.all(np.isfinite(x1)) and isfinite(t1)):
                raise IntegrationFailure(f"non-finite state at t = {t:.6g} s")
            if mode != FLIGHT_MODE:
                contact_time[mode - 1] += t1 - t
            if cols:
                jac = out[jac_slice].copy()
            if dense:
                k = nx + 2 + n_jac
                segments.append(Segment(
                    MODE_CONTACTS[mode], t, t1 - t, x.copy(), x1.copy(),
                    "event" if code in (FLOOR_SWITCH, HAND_SWITCH) else
                    ("time" if code == LIMIT else "step"),
                    (FLOOR if code == FLOOR_SWITCH else HAND) if code in (FLOOR_SWITCH, HAND_SWITCH)
                    else None,
                    out[k + 1:k + 1 + pad].copy(),
                    out[k + 1 + pad:k + 1 + 2 * pad].copy() if mode == HAND_MODE else None,
                    out[k + 1 + 2 * pad:k + 1 + 2 * pad + len(SUMMARY)].copy()))
            x, t = x1, t1
            if code == CONTINUE:
                continue
            # An event exactly at the stop time: the step functions report the
            # switch without advancing, so the stop is checked here as well.
            at_end = t >= stop_time
            if code == FLOOR_SWITCH:
                entering = mode == FLIGHT_MODE
                events.append((t, FLOOR, entering))
                mode = FLOOR_MODE if entering else FLIGHT_MODE
                if entering:
                    touchdowns += 1
                    if floor_entries is not None and touchdowns >= floor_entries:
                        break
            elif code == HAND_SWITCH:
                entering = mode == FLIGHT_MODE
                events.append((t, HAND, entering))
                mode = HAND_MODE if entering else FLIGHT_MODE
            if (code == LIMIT and limit == stop) or at_end:
                if floor_entries is not None:
                    raise IntegrationFailure(
                        f"only {touchdowns} of {floor_entries} floor touchdowns before "
                        f"t = {t_max:.6g} s")
                break
        else:
            raise IntegrationFailure(f"more than {max_steps} steps before t = {t:.6g} s")
        sens = None
        if cols:
            jm = jac.reshape((rows, cols), order="F")
            has_p = jacobian == "parameters"
            sens = Sensitivity(jm[:nx, :nx].copy(), jm[:nx, nx].copy(),
                               jm[:nx, rows:].copy() if has_p else None,
                               jm[nx, :nx].copy(), float(jm[nx, nx]),
                               jm[nx, rows:].copy() if has_p else None)
        return HybridTrajectory(float(t0), t, self._start_state(x0), x.copy(), events,
                                (contact_time[0], contact_time[1]), start_mode, p, segments,
                                sens, step + 1)

    def integrate_batch(self, x0: np.ndarray, t0: np.ndarray, p: np.ndarray, *,
                         floor_entries: int | None = None, floor_exits: int | None = None,
                         periods: float | None = None, t_max: np.ndarray | None = None,
                         jacobian: str | None = "state",
                         jacobian0: np.ndarray | None = None, max_steps: int = 5000,
                         chunk: int = 256) -> BatchResult:
        """Integrate many starts in lockstep until their n-th floor touchdown.

        Every start advances by one step per sweep; the starts of one mode are
        evaluated together by the mode's step function mapped over a batch
        (CasADi ``map``), so the cost per start is the arithmetic, not the Python
        around it. The steps are the same as those of :meth:`integrate`, so the
        results agree with it to the last digit.

        Parameters
        ----------
        x0 : (n, 2) start states; t0 : (n,) start times [s]; p : parameters.
        floor_entries : stop at this touchdown; or ``floor_exits``: at this lift-off;
            or ``periods``: at the time periods·T (the stroboscopic map).
        t_max : (n,) give up at these times [s] (with floor_entries or floor_exits).
        jacobian : None or ``"state"`` (derivatives with respect to x0, t0).
        jacobian0 : (n, 3, 3) Jacobians to chain onto (default: identity), e.g.
            those of a floor bounce shared by many starts.
        max_steps : the most sweeps; a start still running then fails.
        chunk : the largest batch of one mapped step function (smaller
            remainders use chunk/2, chunk/4, ...).
        """
        if sum(a is not None for a in (floor_entries, floor_exits, periods)) != 1:
            raise ValueError("give exactly one of floor_entries, floor_exits and periods")
        p = np.asarray(p, dtype=float)
        period = float(p[PERIOD_INDEX])
        nx, rows = self.n_x, self.n_x + 1
        x = np.array(x0, dtype=float).reshape(-1, nx)
        n = x.shape[0]
        t = np.array(t0, dtype=float).reshape(n)
        if periods is not None:
            stop = np.full(n, float(periods))
        else:
            stop = np.broadcast_to(np.asarray(t_max, dtype=float), (n,)) / period
        stop_time = stop * period - 4 * np.spacing(stop * period)
        cols = self.columns(jacobian)
        if jacobian == "parameters":
            raise ValueError("jacobian: 'parameters' is not offered for batches; use integrate")
        if cols and jacobian0 is not None:
            jac = np.asarray(jacobian0, dtype=float).transpose(0, 2, 1).reshape(
                n, rows * cols).copy()
        else:
            jac = np.tile(np.eye(rows, cols).ravel(order="F"), (n, 1)) if cols else None
        mode = self._initial_modes(x, t, p)
        active = np.ones(n, dtype=bool)
        ok = np.zeros(n, dtype=bool)
        failure = np.full(n, "", dtype=object)
        hand_entries = np.zeros(n, dtype=int)
        touchdowns = np.zeros(n, dtype=int)
        lift_offs = np.zeros(n, dtype=int)
        head = self._head
        width = head + rows * cols
        for _ in range(max_steps):
            if not active.any():
                break
            for md in (FLIGHT_MODE, FLOOR_MODE, HAND_MODE):
                idx = np.flatnonzero(active & (mode == md))
                if idx.size == 0:
                    continue
                limit = stop[idx]
                if md == HAND_MODE:
                    limit = np.minimum(limit, self.next_breakpoints(t[idx], period))
                out = np.empty((idx.size, nx + 2 + rows * cols))
                start = 0
                for size in _batch_sizes(idx.size, chunk):
                    part = slice(start, min(start + size, idx.size))
                    rows_ = idx[part]
                    fn = self._packed(md, jacobian, False, size)
                    buf = fn.input
                    m = rows_.size
                    buf[:m, 0:nx] = x[rows_]
                    buf[:m, nx] = t[rows_]
                    buf[:m, nx + 1] = limit[part]
                    buf[:m, nx + 2:head] = p
                    if cols:
                        buf[:m, head:width] = jac[rows_]
                    if m < size:
                        buf[m:] = buf[0]
                    out[part] = fn()[:m]
                    start += m
                code = out[:, nx + 1].astype(int)
                x[idx] = out[:, :nx]
                t[idx] = out[:, nx]
                if cols:
                    jac[idx] = out[:, nx + 2:nx + 2 + rows * cols]
                bad = ~np.all(np.isfinite(out[:, :nx + 1]), axis=1)
                floor_switch = code == FLOOR_SWITCH
                hand_switch = code == HAND_SWITCH
                entering = md == FLIGHT_MODE
                if entering:
                    touchdowns[idx[floor_switch]] += 1
                    hand_entries[idx[hand_switch]] += 1
                    mode[idx[floor_switch]] = FLOOR_MODE
                    mode[idx[hand_switch]] = HAND_MODE
                else:
                    mode[idx[floor_switch | hand_switch]] = FLIGHT_MODE
                    if md == FLOOR_MODE:
                        lift_offs[idx[floor_switch]] += 1
                # (an event exactly at the stop time is reported without advancing)
                at_stop = ((code == LIMIT) & (limit == stop[idx])) | (t[idx] >= stop_time[idx])
                if periods is not None:
                    done = at_stop
                elif floor_exits is None:
                    done = touchdowns[idx] >= floor_entries
                else:
                    done = lift_offs[idx] >= floor_exits
                timed_out = at_stop & ~done
                ok[idx[done & ~bad]] = True
                failure[idx[bad]] = "non-finite state"
                failure[idx[timed_out & ~bad]] = "the stop was not reached before t_max"
                active[idx[done | bad | timed_out]] = False
        failure[active] = f"more than {max_steps} steps"
        return BatchResult(x, t, None if jac is None else
                           jac.reshape(n, cols, rows).transpose(0, 2, 1),
                           ok, failure, hand_entries, touchdowns)

    def _start_state(self, x0) -> np.ndarray:
        """A start as this model's state vector: (z, v), or (z, v, e, ė) with the
        arm's hand; a 2-vector (z, v) for the arm's hand starts it at rest on its
        command (e = ė = 0)."""
        x = np.array(x0, dtype=float).ravel()
        if x.size == 2 and self.n_x == 4:
            return np.concatenate([x, [0.0, 0.0]])
        if x.size != self.n_x:
            raise ValueError(f"x0: got {x.size} values; allowed: {self.n_x} "
                             f"({', '.join(steps.STATE_NAMES[self.hand_model])})")
        return x

    def _initial_modes(self, x: np.ndarray, t: np.ndarray, p: np.ndarray) -> np.ndarray:
        """:meth:`initial_mode` of many starts at once."""
        aux = np.asarray(self._aux_on(x.shape[0])(x.T, t, p)).reshape(8, -1)
        active = []
        for c in (FLOOR, HAND):
            pen, rate = aux[c], aux[2 + c]
            active.append(((pen > 0) | ((pen == 0) & (rate > 0))) & self.enabled[c])
        if np.any(active[FLOOR] & active[HAND]):
            raise IntegrationFailure("a start touches the floor and the hand at once")
        k_floor, _, d_floor = self.contact_constants(p)
        if d_floor > 0 and np.any(active[FLOOR] & (x[:, 1] >= k_floor / d_floor)):
            i = int(np.flatnonzero(active[FLOOR] & (x[:, 1] >= k_floor / d_floor))[0])
            self.initial_mode(x[i], t[i], p)  # raises with the full reason
        return np.where(active[FLOOR], FLOOR_MODE, np.where(active[HAND], HAND_MODE, FLIGHT_MODE))


_MODELS: dict[tuple, VerticalModel] = {}


def model_of(params: ParameterSet, contacts: tuple[str, ...] = CONTACTS,
             hand_model: str = "ideal") -> VerticalModel:
    """The model of a parameter set's hand trajectory, built once per process.

    One model serves every trajectory of a kind: the built-in shapes by name,
    the trajectory files by their number of harmonics (a file's coefficients
    are inputs of the model, like every other parameter).

    Parameters
    ----------
    params : ParameterSet
        The parameter set whose ``trajectory`` picks the model.
    contacts : tuple of str, optional
        The contacts that exist (:data:`CONTACTS`); ``("floor",)`` removes the hand.
    hand_model : {"ideal", "arm"}, optional
        The ideal hand, or the arm's hand behind its impedance.
    """
    trajectory = params.trajectory.hand_trajectory()
    key = (trajectory.template_identity(), tuple(contacts), hand_model)
    if key not in _MODELS:
        _MODELS[key] = VerticalModel(trajectory, contacts=tuple(contacts), hand_model=hand_model)
    return _MODELS[key]

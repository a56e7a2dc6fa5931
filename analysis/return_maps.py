"""Poincaré return maps of the 1-DoF model and their exact Jacobians.

* :class:`StroboscopicMap` ``P_S^k: x(0) ↦ x(kT)`` at hand phase 0, state ``(z, v)``.
* :class:`TouchdownMap` ``P_F^k`` on the floor-touchdown section ``z = r, v < 0``,
  in coordinates ``(phase, v)``: the k-th next touchdown.

With the arm's hand (``VerticalModel(hand_model="arm")``) both sections add
the hand's deflection from its command and its rate, ``(e, ė)``: the maps are
4-dimensional, their Jacobians 4×4.

Both return a :class:`MapEvaluation` with the image, the Jacobian with
respect to the section coordinates and with respect to the parameter vector
(ordered as :data:`sim.MODEL_KEYS`), obtained from the event-aware
sensitivities of :class:`sim.VerticalModel`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim import MODEL_KEYS, HybridTrajectory, VerticalModel

__all__ = ["MapEvaluation", "ReturnMap", "StroboscopicMap", "TouchdownMap", "SectionError",
           "make_map"]

_RADIUS = MODEL_KEYS.index("ball.radius")
_PERIOD = MODEL_KEYS.index("trajectory.period")


class SectionError(ValueError):
    """A point that does not lie on the map's section (e.g. v >= 0 at touchdown)."""


@dataclass
class MapEvaluation:
    """One evaluation of a return map.

    Attributes
    ----------
    point : section coordinates of the start.
    image : section coordinates of the return.
    residual : ``image − point`` in lifted coordinates (touchdown phase not
        wrapped), zero at a period-k fixed point.
    jacobian : d image / d point (2×2), or None.
    parameter_jacobian : d image / d p (2×len(p)), or None. For the
        touchdown map the phase is taken lifted, ``t_return − kT``, so that this
        is also d residual / d p.
    trajectory : the hybrid trajectory between the two section points.
    """

    point: np.ndarray
    image: np.ndarray
    residual: np.ndarray
    jacobian: np.ndarray | None
    parameter_jacobian: np.ndarray | None
    trajectory: HybridTrajectory


class ReturnMap:
    """Common part of the return maps: model, parameter vector, period multiple.

    Parameters
    ----------
    model : sim.VerticalModel
        The 1-DoF model whose event-aware flow the map follows.
    p : numpy.ndarray
        Parameter vector, ordered as :data:`sim.MODEL_KEYS` (then the hand
        trajectory's data); its ``trajectory.period`` entry is the hand period T [s].
    period_multiple : int
        k >= 1, the returns composed into one map: k hand periods for ``P_S^k``,
        k floor touchdowns for ``P_F^k`` [-].

    Raises
    ------
    ValueError
        If ``period_multiple`` is not an integer >= 1.
    """

    section = "none"
    #: Names of the section coordinates with the ideal hand; the arm's hand
    #: adds its deflection (:attr:`coordinates`).
    base_coordinates: tuple[str, str] = ("", "")

    @property
    def coordinates(self) -> tuple[str, ...]:
        """Names and units of the section coordinates: the ideal hand's two, and
        with the arm's hand also its deflection e [m] and rate ė [m/s]."""
        return self.base_coordinates + (("e [m]", "de/dt [m/s]") if self.model.n_x == 4 else ())

    def __init__(self, model: VerticalModel, p: np.ndarray, period_multiple: int = 1):
        if int(period_multiple) != period_multiple or period_multiple < 1:
            raise ValueError(f"period_multiple: got {period_multiple!r}; allowed: integer >= 1")
        self.model = model
        self.p = np.asarray(p, dtype=float)
        self.k = int(period_multiple)
        self.period = float(self.p[_PERIOD])

    def __call__(self, point) -> np.ndarray:
        return self.evaluate(point).image

    def evaluate(self, point, jacobian: bool = False, parameters: bool = False,
                 dense: bool = False) -> MapEvaluation:  # pragma: no cover
        """Evaluate the map at one section point.

        Parameters
        ----------
        point : array_like, shape (2,)
            The start in section coordinates: ``(z, v)`` [m, m/s] at hand phase 0
            on the strobe section, ``(phase, v)`` [s, m/s] at a floor touchdown.
        jacobian : bool
            Also compute the Jacobian ``DP^k`` with respect to ``point``.
        parameters : bool
            Also compute the Jacobian with respect to :attr:`p` (the state
            Jacobian comes with it).
        dense : bool
            Keep every integration step with its polynomial in the trajectory
            (what the orbit metrics need).

        Returns
        -------
        MapEvaluation
        """
        raise NotImplementedError

    def to_strobe(self, point) -> np.ndarray:  # pragma: no cover
        """The strobe state (z, v) [m, m/s] at the next phase-0 time of the
        trajectory through the section point ``point``."""
        raise NotImplementedError

    def from_strobe(self, state) -> np.ndarray:  # pragma: no cover
        """This section's coordinates of the first crossing after the strobe state
        ``state`` = (z, v) [m, m/s] at t = 0."""
        raise NotImplementedError


class StroboscopicMap(ReturnMap):
    """P_S^k: ``(z, v)`` at t = 0 ↦ ``(z, v)`` at t = kT (hand phase 0)."""

    section = "strobe"
    base_coordinates = ("z [m]", "v [m/s]")

    def evaluate(self, point, jacobian: bool = False, parameters: bool = False,
                 dense: bool = False) -> MapEvaluation:
        """Image of a section point; with ``jacobian`` its Jacobian, with
        ``parameters`` also the Jacobian with respect to p; with ``dense`` the
        trajectory keeps its steps (for the orbit metrics)."""
        x0 = np.asarray(point, dtype=float)
        traj = self.model.integrate(x0, 0.0, self.p, periods=self.k,
                                    jacobian=_jacobian_variant(jacobian, parameters), dense=dense)
        image = traj.final_state
        jac = jac_p = None
        if jacobian or parameters:
            sens = traj.sensitivity
            jac, jac_p = sens.dx_dx0, sens.dx_dp
        return MapEvaluation(x0, image, image - x0, jac, jac_p, traj)

    def to_strobe(self, point) -> np.ndarray:
        """The strobe state of a strobe point: ``point`` itself, (z, v) [m, m/s]."""
        return np.asarray(point, dtype=float)

    def from_strobe(self, state) -> np.ndarray:
        """The strobe coordinates of a strobe state: ``state`` itself, (z, v) [m, m/s]."""
        return np.asarray(state, dtype=float)


class TouchdownMap(ReturnMap):
    """P_F^k on ``z = r, v < 0``: ``(phase, v)`` ↦ the k-th next touchdown.

    The phase lies in [0, T). The residual compares the return time with the
    start time plus kT, which is how a period-k orbit returns.
    """

    section = "floor"
    base_coordinates = ("phase [s]", "v [m/s]")

    def evaluate(self, point, jacobian: bool = False, parameters: bool = False,
                 dense: bool = False) -> MapEvaluation:
        """Image of a touchdown point ``(phase, v)`` [s, m/s]; with ``jacobian``
        its Jacobian, with ``parameters`` also the Jacobian with respect to p
        (of the lifted phase ``t_return − kT``); with ``dense`` the trajectory
        keeps its steps (for the orbit metrics).

        Raises
        ------
        SectionError
            If the touchdown velocity v is not negative.
        sim.IntegrationFailure
            If the k-th next touchdown does not come within (k + 4)·T.
        """
        point = np.asarray(point, dtype=float).ravel()
        phase, v0 = float(point[0]), float(point[1])
        if not v0 < 0:
            raise SectionError(f"touchdown velocity must be negative, got {v0!r} m/s")
        r = self.p[_RADIUS]
        traj = self.model.integrate(np.r_[r, point[1:]], phase, self.p, floor_entries=self.k,
                                    t_max=phase + (self.k + 4) * self.period,
                                    jacobian=_jacobian_variant(jacobian, parameters), dense=dense)
        t_return = traj.t_end
        rest = traj.final_state[1:]  # v, and the arm's hand (e, ė)
        image = np.r_[t_return % self.period, rest]
        residual = np.r_[t_return - self.k * self.period - phase, rest - point[1:]]
        jac = jac_p = None
        if jacobian or parameters:
            s = traj.sensitivity
            jac = np.block([[np.array([[s.dt_dt0]]), s.dt_dx0[None, 1:]],
                            [s.dx_dt0[1:, None], s.dx_dx0[1:, 1:]]])
            if parameters:
                # The start height is r itself, so r also acts through x0.
                jac_p = np.vstack([s.dt_dp, s.dx_dp[1:]])
                jac_p[0, _RADIUS] += s.dt_dx0[0]
                jac_p[1:, _RADIUS] += s.dx_dx0[1:, 0]
                jac_p[0, _PERIOD] -= self.k  # lifted phase t_return − kT
        return MapEvaluation(np.r_[phase, point[1:]], image, residual, jac, jac_p, traj)

    def to_strobe(self, point) -> np.ndarray:
        """The state (z, v) [m, m/s] at the first multiple of T after the touchdown
        ``point`` = (phase, v) [s, m/s], i.e. at the next hand phase 0."""
        point = np.asarray(point, dtype=float).ravel()
        phase = float(point[0])
        cycles = np.ceil(phase / self.period + 1e-12)
        if cycles * self.period <= phase:
            cycles += 1
        traj = self.model.integrate(np.r_[self.p[_RADIUS], point[1:]], phase, self.p,
                                    periods=cycles)
        return traj.final_state

    def from_strobe(self, state) -> np.ndarray:
        """The first touchdown ``(phase, v)`` [s, m/s] after the strobe state
        ``state`` = (z, v) [m, m/s] at t = 0 (phase taken modulo T)."""
        traj = self.model.integrate(np.asarray(state, dtype=float), 0.0, self.p,
                                    floor_entries=1, t_max=(self.k + 4) * self.period)
        return np.r_[traj.t_end % self.period, traj.final_state[1:]]


def _jacobian_variant(jacobian: bool, parameters: bool) -> str | None:
    if parameters:
        return "parameters"
    return "state" if jacobian else None


def make_map(section: str, model: VerticalModel, p: np.ndarray, period_multiple: int = 1) -> ReturnMap:
    """The return map of a section name.

    Parameters
    ----------
    section : {"strobe", "floor"}
        ``"strobe"``: :class:`StroboscopicMap` ``P_S^k``; ``"floor"``:
        :class:`TouchdownMap` ``P_F^k``.
    model : sim.VerticalModel
        The 1-DoF model.
    p : numpy.ndarray
        Its parameter vector (:data:`sim.MODEL_KEYS`, then the trajectory's data).
    period_multiple : int
        k >= 1, the orbit's period in hand periods [-].

    Raises
    ------
    ValueError
        For an unknown section name (or a ``period_multiple`` below 1).
    """
    maps = {"strobe": StroboscopicMap, "floor": TouchdownMap}
    if section not in maps:
        raise ValueError(f"section: got {section!r}; allowed: {', '.join(maps)}")
    return maps[section](model, p, period_multiple)


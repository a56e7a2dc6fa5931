"""Solver output off the terminal (analysis.solver_output): CasADi's
warnings during a solve are captured, counted and logged once."""

import logging

import casadi as ca

from analysis.solver_output import captured_solver_output


def _nan_prone_solver():
    """IPOPT on a problem whose constraint is undefined left of x = 0.5, from
    x = 0: its first evaluations are NaN."""
    x = ca.MX.sym("x")
    return ca.nlpsol("s", "ipopt", {"x": x, "f": (x - 1) ** 2, "g": ca.sqrt(x - 0.5)},
                     {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"})


def test_warnings_are_captured_counted_and_logged_once(capfd, caplog):
    """Nothing reaches the terminal; the count and the first warning are kept,
    and the log has one line for the solve."""
    solver = _nan_prone_solver()
    with caplog.at_level(logging.INFO, logger="analysis.solver_output"):
        with captured_solver_output("sqrt") as printed:
            solver(x0=0.0, lbg=0, ubg=10)
    assert printed.warnings >= 1
    assert "NaN detected" in printed.first_warning
    terminal = capfd.readouterr()
    assert "WARNING" not in terminal.out + terminal.err
    lines = [r.getMessage() for r in caplog.records if r.name == "analysis.solver_output"]
    assert len(lines) == 1 and lines[0].startswith(f"sqrt: {printed.warnings} solver warning")


def test_a_quiet_solve_logs_nothing(caplog):
    """A solve without warnings: a count of 0, no first warning, no log line."""
    x = ca.MX.sym("x")
    solver = ca.nlpsol("q", "ipopt", {"x": x, "f": (x - 1) ** 2},
                       {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"})
    with caplog.at_level(logging.INFO, logger="analysis.solver_output"):
        with captured_solver_output("quiet") as printed:
            solver(x0=0.0)
    assert printed.warnings == 0 and printed.first_warning is None
    assert not [r for r in caplog.records if r.name == "analysis.solver_output"]

"""Low-overhead calls of CasADi functions from Python.

A CasADi ``Function`` called with numpy arrays spends some 40 µs converting
arguments and results, far more than evaluating a small model. Its buffer
interface evaluates in place on preallocated numpy arrays in about 1 µs;
:class:`FastFunction` wraps it for dense inputs and outputs.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

__all__ = ["FastFunction", "dense_function"]


def dense_function(name: str, inputs: list, outputs: list) -> ca.Function:
    """A CasADi Function whose outputs are stored dense (no structural zeros),
    as :class:`FastFunction` needs.

    Parameters
    ----------
    name : str
        Name of the function (also its symbol in generated code).
    inputs : list of casadi.SX or casadi.MX
        The symbolic inputs.
    outputs : list of casadi.SX or casadi.MX
        Expressions of the inputs; each is densified.
    """
    return ca.Function(name, inputs, [ca.densify(o) for o in outputs])


class FastFunction:
    """Call a CasADi Function through its buffer interface.

    Inputs are copied into preallocated arrays (column-major for matrices);
    outputs are returned as fresh numpy arrays shaped like the CasADi outputs
    (vectors as 1-D arrays); a single output is returned alone, several as a
    tuple.

    Parameters
    ----------
    function : casadi.Function
        The function to call; all its outputs must be dense
        (:func:`dense_function`), else ``ValueError``.
    """

    def __init__(self, function: ca.Function):
        self.function = function
        for i in range(function.n_out()):
            if function.nnz_out(i) != function.numel_out(i):
                raise ValueError(f"{function.name()}: output {i} is sparse; build it with "
                                 "dense_function")
        self._buffer, self._run = function.buffer()
        self._args = [np.zeros(function.numel_in(i)) for i in range(function.n_in())]
        self._res = [np.zeros(function.numel_out(i)) for i in range(function.n_out())]
        self._shapes = [(function.size1_out(i), function.size2_out(i))
                        for i in range(function.n_out())]
        for i, a in enumerate(self._args):
            self._buffer.set_arg(i, memoryview(a))
        for i, r in enumerate(self._res):
            self._buffer.set_res(i, memoryview(r))

    def __call__(self, *args):
        for dst, src in zip(self._args, args):
            if np.ndim(src) > 1:
                dst[:] = np.ravel(src, order="F")
            else:
                dst[:] = src
        self._run()
        out = []
        for r, (rows, cols) in zip(self._res, self._shapes):
            out.append(r.copy() if cols == 1 else r.reshape((rows, cols), order="F").copy())
        return out[0] if len(out) == 1 else tuple(out)


class PackedFunction:
    """A CasADi Function of one dense vector input and one dense vector output,
    evaluated in place on numpy buffers.

    With ``batch = n`` the function is mapped over n columns: :attr:`input` is
    then an (n, n_in) array whose rows are the individual inputs, and
    :attr:`output` an (n, n_out) array.

    The caller writes :attr:`input` and calls the object; the returned array is
    :attr:`output` itself, overwritten by the next call.
    """

    def __init__(self, function: ca.Function, batch: int | None = None):
        if function.n_in() != 1 or function.n_out() != 1:
            raise ValueError(f"{function.name()}: expected one input and one output")
        self.function = function
        evaluated = function if batch is None else function.map(batch, "serial")
        self.n_in, self.n_out = function.numel_in(0), function.numel_out(0)
        shape_in = self.n_in if batch is None else (batch, self.n_in)
        shape_out = self.n_out if batch is None else (batch, self.n_out)
        # (n, n_in) in C order is CasADi's column-major (n_in, n).
        self.input = np.zeros(shape_in)
        self.output = np.zeros(shape_out)
        self._evaluated = evaluated  # kept alive: the buffer refers to it
        self._buffer, self._run = evaluated.buffer()
        self._buffer.set_arg(0, memoryview(self.input.reshape(-1)))
        self._buffer.set_res(0, memoryview(self.output.reshape(-1)))

    def __call__(self) -> np.ndarray:
        self._run()
        return self.output


class BufferedFunction:
    """A dense CasADi Function of several inputs and outputs evaluated in place.

    :attr:`inputs` and :attr:`outputs` are 1-D numpy arrays holding each
    argument column-major (an (r, c) matrix argument is the C-order array of
    shape (c, r) flattened); write the inputs, call, read the outputs (they
    are overwritten by the next call).
    """

    def __init__(self, function: ca.Function):
        for i in range(function.n_out()):
            if function.nnz_out(i) != function.numel_out(i):
                raise ValueError(f"{function.name()}: output {i} is sparse")
        self.function = function
        self.inputs = [np.zeros(function.numel_in(i)) for i in range(function.n_in())]
        self.outputs = [np.zeros(function.numel_out(i)) for i in range(function.n_out())]
        self._buffer, self._run = function.buffer()
        for i, a in enumerate(self.inputs):
            self._buffer.set_arg(i, memoryview(a))
        for i, r in enumerate(self.outputs):
            self._buffer.set_res(i, memoryview(r))

    def __call__(self) -> list[np.ndarray]:
        self._run()
        return self.outputs

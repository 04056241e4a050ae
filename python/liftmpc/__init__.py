"""liftmpc: Python client of liftmpc-service (docs/python.md).

    import liftmpc, numpy as np
    with liftmpc.Client(domain=5) as c:
        c.define("examples/chain4.json")          # or a dict in the JSON form (docs/ocp.md)
        sol = c.solve("chain4", np.zeros(nx))     # Solution: u0, U (N x nu), X (N+1 x nx), stats
        with c.subscribe("chain4", print):        # callback on every solution of the OCP
            ...
        c.remove("chain4")

Errors are exceptions that name the field: DefinitionError (a rejected or malformed
definition; .field, .reason, .errors), SolveError (a solution that is not SUCCESS,
e.g. INVALID_INPUT "x0: expected 18 values"; .status, .field, .solution),
TimeoutError (nothing answered in time), Error (their base).
"""
import json
import math
import os
import re

import numpy as np

from . import _core

__version__ = _core.__version__
__all__ = ["Client", "Solution", "Subscription", "Error", "TimeoutError", "DefinitionError", "SolveError",
           "load_definition", "__version__"]

Error = _core.Error
TimeoutError = _core.TimeoutError  # noqa: A001 (liftmpc.TimeoutError, a liftmpc.Error)

_FIELD_LINE = re.compile(r"^\s*([A-Za-z_][\w.\[\],\- ]*?): (.*)$")


_NEXT_FIELD = re.compile(r";\s+(?=[A-Za-z_][\w.\[\],]*: )")


def _split_errors(message):
    """'field: reason' items (one per line, or joined by '; ') -> [(field, reason)]
    (an item without a field -> ('', item))."""
    out = []
    for line in (message or "").splitlines():
        for item in _NEXT_FIELD.split(line):
            if not item.strip():
                continue
            m = _FIELD_LINE.match(item)
            out.append((m.group(1), m.group(2)) if m else ("", item.strip()))
    return out


class _FieldError(Error):
    def __init__(self, message):
        super().__init__(message)
        self.message = message
        self.errors = _split_errors(message)
        self.field, self.reason = self.errors[0] if self.errors else ("", message)


class DefinitionError(_FieldError, ValueError):
    """A definition the service rejected (code REJECTED / FAILED) or that is not valid
    JSON of an OcpDefinition (code INVALID_JSON). .field / .reason: the first error;
    .errors: every (field, reason); .code; .ocp_id; .status (the service's status dict,
    None for INVALID_JSON)."""

    def __init__(self, message, code, ocp_id, status=None):
        super().__init__(message)
        self.code = code
        self.ocp_id = ocp_id
        self.status = status


class SolveError(_FieldError):
    """A solution whose status is not SUCCESS. .status (e.g. "INVALID_INPUT"),
    .field / .reason (from its message), .solution (the Solution)."""

    def __init__(self, solution):
        super().__init__(solution.message or solution.status)
        self.status = solution.status
        self.solution = solution

    def __str__(self):
        return f"{self.status}: {self.message}"


class Solution:
    """One RTI solution. u0: (nu,), U: (N, nu), X: (N+1, nx) numpy arrays; status
    ("SUCCESS", ...); message (empty on success, else "field: reason"); stats (dict:
    feedback_us, preparation_us, integration_us, condensing_us, qp_us, total_us,
    qp_iterations, sqp_iterations, kkt_residual, cost); ocp_id, sequence, stamp_ns."""

    __slots__ = ("ocp_id", "sequence", "stamp_ns", "status", "message", "u0", "U", "X", "stats")

    def __init__(self, d):
        for k in self.__slots__:
            setattr(self, k, d[k])

    @property
    def ok(self):
        return self.status == "SUCCESS"

    def __repr__(self):
        return (f"Solution(ocp_id={self.ocp_id!r}, sequence={self.sequence}, status={self.status}, "
                f"u0={np.array2string(self.u0, precision=4)}, feedback_us={self.stats['feedback_us']:.1f})")


class Subscription:
    """Handle of Client.subscribe(); the callback stops on cancel(), at the end of a
    with block, or when the handle is garbage collected."""

    def __init__(self, core):
        self._core = core

    def cancel(self):
        self._core.cancel()

    @property
    def active(self):
        return self._core.active

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.cancel()


def _jsonable(v):
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return _jsonable(v.tolist())
    if isinstance(v, (np.floating, float)):
        f = float(v)
        if math.isnan(f):
            return "nan"
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        return f
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


def load_definition(path):
    """Reads an OcpDefinition JSON file (docs/ocp.md) into a dict."""
    with open(os.fspath(path), encoding="utf-8") as f:
        return json.load(f)


def _definition_text(definition):
    if isinstance(definition, dict):
        return json.dumps(_jsonable(definition)), str(definition.get("id", ""))
    if isinstance(definition, (str, os.PathLike)):
        s = os.fspath(definition)
        if s.lstrip().startswith("{"):
            text = s
        else:
            with open(s, encoding="utf-8") as f:
                text = f.read()
        try:
            ocp_id = str(json.loads(text).get("id", ""))
        except (ValueError, AttributeError):
            ocp_id = ""
        return text, ocp_id
    raise TypeError(f"definition: expected a dict, a JSON file path or JSON text, got {type(definition).__name__}")


class Client:
    """A client of liftmpc-service on one DDS domain (0..232). transport: "both"
    (shared memory + UDP on 127.0.0.1, the default), "shm", "udp" (127.0.0.1 only) or
    "profile" (as the Fast DDS XML `profile` says). timeout: default seconds of every
    blocking call. ros2_names: ROS 2 topic and type names (rt/liftmpc/..., for a
    liftmpc-service started with --ros2-names; docs/dds.md, "Naming"). Thread-safe; callbacks run on a DDS thread (keep them short, do not
    call define / solve / remove from inside one)."""

    def __init__(self, domain=0, transport="both", profile=None, name=None, timeout=5.0, ros2_names=False):
        self._timeout = float(timeout)
        self._core = _core.Client(int(domain), transport, os.fspath(profile) if profile else "", name or "",
                                  bool(ros2_names))

    @property
    def domain(self):
        return self._core.domain

    def _t(self, timeout):
        return self._timeout if timeout is None else float(timeout)

    def wait_for_service(self, timeout=None):
        """True once a liftmpc-service is matched on every topic."""
        return self._core.wait_for_service(self._t(timeout))

    def define(self, definition, timeout=None):
        """Defines (or replaces) an OCP from a dict in the JSON form, a JSON file path or
        JSON text. Returns the status dict (code "ACCEPTED", dims); raises DefinitionError
        naming the field when the service rejects it or the JSON is malformed."""
        text, ocp_id = _definition_text(definition)
        try:
            st = self._core.define_json(text, self._t(timeout))
        except ValueError as e:
            raise DefinitionError(str(e), "INVALID_JSON", ocp_id) from None
        if st["code"] != "ACCEPTED":
            raise DefinitionError(st["message"], st["code"], st["ocp_id"], st)
        return st

    def remove(self, ocp_id, timeout=None):
        """Removes an OCP; returns the status dict (code "REMOVED"; for an id that was
        not defined the message says so)."""
        return self._core.remove(ocp_id, self._t(timeout))

    def solve(self, ocp_id, x0, *, yref=None, yref_N=None, parameters=None, sequence=None, timeout=None,
              check=True):
        """One RTI step from the state x0 (array-like, nx values); optional new references
        (yref: ny or N*ny, yref_N: ny_N) and parameters (np or (N+1)*np). Returns a
        Solution; with check=True (default) a status other than SUCCESS raises SolveError."""
        sol = Solution(self._core.solve(ocp_id, x0, yref, yref_N, parameters, sequence, self._t(timeout)))
        if check and not sol.ok:
            raise SolveError(sol)
        return sol

    def subscribe(self, ocp_id, callback):
        """Calls callback(Solution) for every solution of ocp_id ("" = every OCP), from
        any client's estimates. An exception in the callback is reported by
        sys.unraisablehook and does not stop the subscription."""
        if not callable(callback):
            raise TypeError("callback: expected a callable")
        return Subscription(self._core.subscribe(ocp_id, lambda d: callback(Solution(d))))

    def close(self):
        """Destroys the participant (also done when the Client is garbage collected)."""
        self._core = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

"""The certificate's reading of a plan.json document (docs/math.md section 8); its checks of the
document against itself and against its spec are in :mod:`planner.certify.consistency`.

Every field a user reads is read here, strictly: a field that is missing or not a number is
recorded (check ``document``) and read as NaN, so that every check that needs it fails rather
than being skipped. The checks need no re-planning: they compare the plan's arrays with each
other (footholds with the steps, ``total_cost`` with the steps' costs, the top-level apex
velocity with the steps', ``com_path.length`` with the pieces, the grid and NLP records with the
landscapes) and with the spec (start and waypoints, F0, apex velocities, step count).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..geometry.hermite import HermiteSegment
from ..geometry.path import ComPath

#: Largest |tangent| of a path piece, in units of its chord |p1 - p0| [-]: the planner's pieces
#: stay within 2 (measured on the shipped plans); a longer tangent makes the piece loop or its
#: graph degenerate, and the certificate does not integrate such a path.
MAX_TANGENT_RATIO = 1e3
@dataclass
class Step:
    """One step as the document gives it (NaN where a number is missing)."""

    where: str                       # "steps[k]"
    index: float
    back: np.ndarray
    front: np.ndarray
    cost: float
    x: float
    z: float
    xdot: float
    zdot: float
    t_back: float
    t_front: float
    v_back: float
    v_front: float
    grid: dict | None = None
    nlp: dict | None = None
    landscape: dict | None = None
    contact: dict | None = None
    warnings: tuple = ()
    double_support: dict | None = None   # {x_td, x_lo, t_td, t_lo}; None: the instant switch


@dataclass
class Document:
    """A plan.json mapping read field by field; ``missing`` lists what could not be read."""

    data: dict
    missing: list[str] = field(default_factory=list)
    #: (field, why, value, tolerance) when the CoM path is unusable though its numbers are there
    path_problem: tuple | None = None

    # -- typed reads ---------------------------------------------------------------------------
    def number(self, obj, key, where: str) -> float:
        value = obj.get(key) if isinstance(obj, dict) else None
        if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                not math.isfinite(float(value)):
            self.missing.append(f"{where}.{key}" if where else str(key))
            return math.nan
        return float(value)

    def point(self, value, where: str) -> np.ndarray:
        """Two finite JSON numbers (not strings, not bools), or NaNs and ``where`` missing."""
        if not (isinstance(value, list) and len(value) == 2 and
                all(_is_kind(v, float) for v in value)):
            self.missing.append(where)
            return np.full(2, math.nan)
        return np.array(value, float)

    def mapping(self, obj, key, where: str, required: bool = True) -> dict | None:
        value = obj.get(key) if isinstance(obj, dict) else None
        if not isinstance(value, dict):
            if required or value is not None:
                self.missing.append(f"{where}.{key}" if where else str(key))
            return None
        return value

    def array(self, obj, key, where: str, required: bool = True) -> list | None:
        value = obj.get(key) if isinstance(obj, dict) else None
        if not isinstance(value, list):
            if required or value is not None:
                self.missing.append(f"{where}.{key}" if where else str(key))
            return None
        return value

    def typed(self, obj, key, where: str, kinds, required: bool = True, null: bool = False):
        """``obj[key]`` when it is one of ``kinds`` (never a bool for a number kind, a finite
        float); recorded as missing otherwise. ``required``: absence is missing too; ``null``:
        null is allowed."""
        name = f"{where}.{key}" if where else str(key)
        if not isinstance(obj, dict) or key not in obj:
            if required:
                self.missing.append(name)
            return None
        value = obj[key]
        if value is None and null:
            return None
        if not _is_kind(value, kinds):
            self.missing.append(name)
            return None
        return value

    def items(self, values, where: str, kinds, null: bool = False) -> None:
        """Every element of the list ``values`` one of ``kinds`` (``null``: or None)."""
        if _plainly_of_kind(values, kinds, null):
            return
        for i, v in enumerate(values):
            if not ((v is None and null) or _is_kind(v, kinds)):
                self.missing.append(f"{where}[{i}]")

    def fields(self) -> None:
        """The fields that only describe how the plan was made (timings, solver reports,
        messages): not checked against anything, but of their type, as plan.json says."""
        d = self.data
        self.typed(d, "problem", "", str)
        self.typed(d, "message", "", str, required=False)
        self.typed(d, "verification", "", dict, required=False, null=True)
        self._numbers_mapping(d, "timings", "")
        self._strings(d, "warnings", "")
        com = d.get("com_path") if isinstance(d.get("com_path"), dict) else {}
        self.typed(d, "schema_version", "", str, required=False)
        self.typed(d, "planner_version", "", str, required=False)
        if planned_path(com):
            self.typed(com, "family_length", "com_path", float)
            self._numbers_mapping(com, "seconds", "com_path")
            self.typed(com, "nlp_length", "com_path", float, null=True)
            self.typed(com, "nlp_status", "com_path", str, null=True)
            z = self.typed(com, "waypoint_z", "com_path", list)
            if z is not None:
                self.items(z, "com_path.waypoint_z", float)
        for k, s in enumerate(d.get("steps") if isinstance(d.get("steps"), list) else []):
            if not isinstance(s, dict):
                continue
            where = f"steps[{k}]"
            self.typed(s, "index", where, int)
            self._strings(s, "warnings", where)
            grid = s.get("grid")
            if isinstance(grid, dict):
                self.typed(grid, "evaluated", f"{where}.grid", int)
                self.typed(grid, "seconds", f"{where}.grid", float)
            nlp = s.get("nlp")
            if isinstance(nlp, dict):
                w = f"{where}.nlp"
                self.typed(nlp, "status", w, str)
                self.typed(nlp, "seconds", w, float)
                self.typed(nlp, "solves", w, int)
                self.typed(nlp, "iterations", w, int)
                self.typed(nlp, "used", w, bool)
                self._strings(nlp, "statuses", w)
                self.typed(nlp, "solver", w, str, required=False)   # newton | ipopt

    def _numbers_mapping(self, obj, key, where: str) -> None:
        m = self.typed(obj, key, where, dict, required=False)
        for name, v in (m or {}).items():
            if not _is_kind(v, float):
                self.missing.append(f"{where}.{key}.{name}" if where else f"{key}.{name}")

    def _strings(self, obj, key, where: str) -> None:
        values = self.typed(obj, key, where, list, required=False)
        if values is not None:
            self.items(values, f"{where}.{key}" if where else key, str)

    # -- the plan ------------------------------------------------------------------------------
    def read(self) -> None:
        d = self.data
        status = d.get("status")
        if status not in ("ok", "infeasible"):
            self.missing.append("status")
        self.status = status if isinstance(status, str) else "?"
        self.apex_velocity = self.number(d, "apex_velocity", "")
        feet = self.array(d, "footholds", "") or []
        self.footholds = [self.point(f, f"footholds[{k}]") for k, f in enumerate(feet)]
        self.total_cost = self.number(d, "total_cost", "")
        cost_function = d.get("cost_function")
        if not isinstance(cost_function, str):
            self.missing.append("cost_function")
        self.cost_function = cost_function if isinstance(cost_function, str) else None
        planner = d.get("planner")
        if not isinstance(planner, str):
            self.missing.append("planner")
        self.planner = planner if isinstance(planner, str) else None
        self.path = self._path()
        self.steps = [self._step(s, k) for k, s in enumerate(self.array(d, "steps", "") or [])]
        self.fields()

    def _path(self) -> ComPath | None:
        com = self.mapping(self.data, "com_path", "")
        self.com_path = com or {}
        self.path_length = self.number(com or {}, "length", "com_path")
        segments = self.array(com or {}, "segments", "com_path") or []
        pieces = []
        for k, seg in enumerate(segments):
            where = f"com_path.segments[{k}]"
            if not isinstance(seg, dict):
                self.missing.append(where)
                return None
            pts = [self.point(seg.get(n), f"{where}.{n}") for n in ("p0", "p1", "m0", "m1")]
            if not all(np.all(np.isfinite(p)) for p in pts):
                return None
            chord = float(np.hypot(*(pts[1] - pts[0])))
            for name, m in (("m0", pts[2]), ("m1", pts[3])):
                ratio = float(np.hypot(*m)) / chord if chord > 0 else math.inf
                if not ratio <= MAX_TANGENT_RATIO:
                    # such a piece loops or is numerically degenerate: not integrated (the
                    # integration in time would take without bound)
                    why = (f"|{name}| / |p1 - p0| (chord {chord:.3g} m): a degenerate piece, "
                           "not integrated")
                    self.path_problem = (f"{where}.{name}", why, ratio, MAX_TANGENT_RATIO)
                    return None
            piece = HermiteSegment.make(*pts)
            with np.errstate(all="ignore"):
                finite = bool(np.all(np.isfinite(piece.coefficients())))
            if not finite:
                self.path_problem = (where, "its polynomial overflows: not integrated", None, None)
                return None
            pieces.append(piece)
        if not pieces:
            if segments == []:
                self.missing.append("com_path.segments")
            return None
        try:
            return ComPath(tuple(pieces))
        except (ValueError, TypeError):
            self.missing.append("com_path.segments")
            return None

    def _step(self, s, k: int) -> Step:
        where = f"steps[{k}]"
        if not isinstance(s, dict):
            self.missing.append(where)
            s = {}
        tr = self.mapping(s, "transition", where) or {}
        v = s.get("apex_velocity")
        if not (isinstance(v, list) and len(v) == 2):
            self.missing.append(f"{where}.apex_velocity")
            v = [None, None]
        vb, vf = (self.number({"v": a}, "v", f"{where}.apex_velocity[{j}]") for j, a in enumerate(v))
        warnings = s.get("warnings", ())
        return Step(where, self.number(s, "index", where),
                    self.point(s.get("from"), f"{where}.from"),
                    self.point(s.get("to"), f"{where}.to"),
                    self.number(s, "cost", where),
                    *(self.number(tr, n, f"{where}.transition")
                      for n in ("x", "z", "xdot", "zdot", "t_back", "t_front")),
                    vb, vf,
                    self.mapping(s, "grid", where, required=False),
                    self.mapping(s, "nlp", where, required=False),
                    self.mapping(s, "landscape", where, required=False),
                    self.mapping(s, "contact", where, required=False),
                    tuple(w for w in warnings if isinstance(w, str)) if isinstance(warnings, list)
                    else (), self.mapping(s, "double_support", where, required=False))


#: The fields of a planned path's report (``com_path``): any of them marks the path planned,
#: and then all are read (a path the caller gave has none).
PLANNED_PATH_KEYS = ("family_length", "nlp_length", "method_used", "nlp_status", "waypoint_z")


def planned_path(com: dict) -> bool:
    """Whether ``com_path`` reports a planned path (any of :data:`PLANNED_PATH_KEYS`)."""
    return isinstance(com, dict) and any(k in com for k in PLANNED_PATH_KEYS)


def _plainly_of_kind(values, kinds, null: bool) -> bool:
    """A quick sufficient test of :meth:`Document.items` on a whole list: every element a
    finite Python float (``float`` in ``kinds``) or an int within 2**53 (``int`` in ``kinds``),
    or None where ``null``. False means only "look at each element"."""
    kinds = kinds if isinstance(kinds, tuple) else (kinds,)
    present = [v for v in values if v is not None] if null else values
    if float in kinds and all(type(v) is float for v in present):
        return all(map(math.isfinite, present))
    if int in kinds and all(type(v) is int for v in present):
        return all(-2**53 <= v <= 2**53 for v in present)
    return False


def _is_kind(value, kinds) -> bool:
    """``value`` is of one of ``kinds``: ``float`` is any finite JSON number, ``int`` an
    integer (a float without a fraction too, within 2**53), ``bool`` only true/false."""
    kinds = kinds if isinstance(kinds, tuple) else (kinds,)
    for kind in kinds:
        if kind is bool:
            if isinstance(value, bool):
                return True
        elif isinstance(value, bool):
            continue
        elif kind is float:
            if isinstance(value, (int, float)) and math.isfinite(float(value)):
                return True
        elif kind is int:
            if isinstance(value, int) and abs(value) <= 2**53 or (
                    isinstance(value, float) and math.isfinite(value) and value.is_integer()
                    and abs(value) <= 2**53):
                return True
        elif isinstance(value, kind):
            return True
    return False


def read_document(data: dict) -> Document:
    doc = Document(data)
    doc.read()
    return doc

"""What a model declares about itself: parameters, options, unknowns, outputs,
and how its equilibria are best reached (its solve hints).

A model module exposes one :class:`ModelSpec`. The case loader validates a
case file against it, so every model gets the same checks and messages.

Solve hints are data, not callbacks into the solver: a model says which
unknowns form the seed's inner problem, which unknown and equation make its
spin balance, where a scan may bracket its roots, and by which steps a cold
start is reached (:class:`StartStep`); the solve layer reads them and does
the work. A hint may carry a pure function of arrays and the case (an
estimate, a transfer between meshes), never a call of a solver.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Callable, Sequence


@dataclass(frozen=True)
class ParamSpec:
    """A case parameter.

    ``unit`` is the SI unit used inside (``""`` for a pure number). Numeric
    parameters become entries of the symbolic parameter vector ``p``; a
    ``structural`` parameter (a mesh count, say) changes the graph and is
    therefore not in ``p``: a new value builds (and caches) a new graph.
    """

    name: str
    unit: str
    description: str
    min: float | None = None
    min_inclusive: bool = False
    max: float | None = None
    max_inclusive: bool = True
    integer: bool = False
    structural: bool = False
    required: bool = True
    # options -> whether the parameter is needed for that configuration
    needed: Callable[[dict], bool] | None = None

    def is_needed(self, options: dict) -> bool:
        return self.required and (self.needed is None or self.needed(options))

    def expectation(self, written_unit: str = "") -> str:
        """What a value must be; ``written_unit``: the unit the user wrote, in which the bounds are also
        given (a value typed in deg is told its limit in deg, not only in rad)."""
        kind = "an integer" if self.integer else "a number"
        if self.unit:
            kind += f" with a unit convertible to {self.unit}"
        bounds = []
        if self.min is not None:
            bounds.append(((">= " if self.min_inclusive else "> "), self.min))
        if self.max is not None:
            bounds.append((("<= " if self.max_inclusive else "< "), self.max))
        if bounds:
            text = " and ".join(f"{op}{v:g}" for op, v in bounds) + (f" {self.unit}" if self.unit else "")
            other = _in_unit(bounds, self.unit, written_unit)
            kind += f" ({text}{'; ' + other if other else ''})"
        return kind


def _in_unit(bounds, unit, written):
    """``bounds`` [(op, SI value)] in the unit ``written`` ("" where it is the SI unit, none, or all
    the bounds are zero: 0 is 0 in every unit of a quantity without an offset)."""
    if not unit or not written or written == unit or all(v == 0 for _, v in bounds):
        return ""
    from .units import convert
    try:
        parts = [f"{op}{convert(v, unit, written):.6g}" for op, v in bounds]
    except (TypeError, ValueError, AttributeError):     # pint cannot convert back (offset units): SI alone
        return ""
    return " and ".join(parts) + f" {written}"


@dataclass(frozen=True)
class OptionSpec:
    """A configuration choice (formulation, solver variant); structural."""

    name: str
    choices: tuple
    default: object
    description: str


@dataclass(frozen=True)
class UnknownSpec:
    """A named unknown that a case may give an initial guess for."""

    name: str
    unit: str
    description: str


# ---------------------------------------------------------------------------- solve hints
@dataclass(frozen=True)
class InnerProblem:
    """The seed's inner problem: ``hold`` these unknowns, drop the ``release``d residuals
    ([decelerator-FE] "Method of Solution"); the outer step moves the held ones."""

    hold: tuple
    release: tuple

    def __post_init__(self):
        object.__setattr__(self, "hold", tuple(self.hold))
        object.__setattr__(self, "release", tuple(self.release))
        if len(self.hold) != len(self.release):
            raise ValueError("an inner problem holds as many unknowns as it releases residuals")


@dataclass(frozen=True)
class SpinBalance:
    """The spin-rate unknown and the torque balance that settles it (spin curves, spin stability).
    ``sign``: +1 where the residual has the sense of ``I dOmega/dt`` (driving torque positive), -1 where
    the model writes it the other way (the spin-stability criterion reads it, :mod:`samara_nlp.solve.stability`)."""

    unknown: str
    residual: str
    sign: float = 1.0


@dataclass(frozen=True)
class Stage:
    """One stage of a parameter homotopy: move ``values`` ({parameter: (start, end)})
    in ``steps`` steps (geometrically for scale factors). ``start``/``end`` are
    numbers, ``None`` (the current value) or functions of the target
    parameters ``{name: SI value}`` of the problem being solved
    (``lambda P: P["fabric.slack_strain_width"]``: the case's own value).
    ``tol_between``: the residual tolerance of its points before the end (its start and the
    intermediate steps: only a start for the next step); ``None``: the homotopy's own.
    ``max_failures``: the stage gives up after this many failed steps (``None``: it halves a failed step
    down to the homotopy's minimum fraction), for a stage with a cheaper way round it
    (:attr:`StartStep.otherwise`)."""

    values: dict
    steps: int = 4
    geometric: bool = False
    label: str = ""
    tol_between: float | None = None
    max_failures: int | None = None


@dataclass(frozen=True)
class Scan:
    """Where a scan of one held unknown may bracket the roots of the equation it settles.

    ``hold``/``release``: the unknown prescribed and the residual released.
    The walk is either a grid ``grid`` (multiples of the start value of
    ``hold``) or adaptive steps of ``step`` (a multiple of the start value)
    within ``bounds`` (multiples of the start value). ``inner`` solves the
    held problem by inner/outer with that split, ``full_inner`` the full
    system from a bracket (else Newton). ``options`` names the structural
    options of the system the scan runs on, with ``to_variant(x)`` and
    ``from_variant(x)`` converting unknowns; ``complete`` says the scan
    covers every place a root can be (``roots`` then uses it).
    """

    hold: str
    release: str
    grid: tuple | None = None
    bounds: tuple | None = None
    step: float | None = None
    inner: InnerProblem | None = None
    full_inner: InnerProblem | None = None
    options: dict = field(default_factory=dict)
    to_variant: Callable | None = None
    from_variant: Callable | None = None
    complete: bool = True


@dataclass(frozen=True)
class Scan2D:
    """Where a scan of two held unknowns finds every root of a rectangle
    (:mod:`samara_nlp.solve.scan2d`): ``hold`` the two unknowns prescribed on
    the ``grids`` (two increasing sequences of SI values), ``release`` the two
    residuals they settle (their winding numbers count the roots); the other
    unknowns are solved at every node. ``complete`` says the rectangle covers
    every place a root can be (``roots`` then uses it)."""

    hold: tuple
    release: tuple
    grids: tuple
    complete: bool = True

    def __post_init__(self):
        object.__setattr__(self, "hold", tuple(self.hold))
        object.__setattr__(self, "release", tuple(self.release))
        object.__setattr__(self, "grids", tuple(tuple(float(v) for v in g) for g in self.grids))
        if len(self.hold) != 2 or len(self.release) != 2 or len(self.grids) != 2:
            raise ValueError("a 2-D scan holds two unknowns on two grids and releases two residuals")
        if any(len(g) < 2 or any(b <= a for a, b in zip(g, g[1:])) for g in self.grids):
            raise ValueError("a 2-D scan's grids are increasing, with two values at least")


@dataclass(frozen=True)
class StartStep:
    """One step of the way from a model's estimate to its first solution.

    ``method``: ``"newton"``, ``"inner_outer"`` (full system, by the hints'
    inner problem), ``"homotopy"`` (the ``stages``) or ``"variant"`` (solve the
    system built with ``options`` and map its solution by ``transfer(x, system)``).
    ``problem``: ``"full"`` or ``"inner"`` (the hints' inner problem, its held
    unknowns fixed at the start values). ``set``: parameters changed from this
    step on (numbers or functions of the target parameters; a later homotopy
    stage moves them back). ``start(system)``: the start to use instead of the current point
    (a pure estimate). ``lift(system) -> (lifted, up, down)``: the step runs on another system of the same
    parameters whose unknowns extend the model's (``up(x, p)`` the lifted start, ``down(x)`` back), as a
    tension-only net with its cords' tensions as unknowns. ``chords``: chord steps per factorisation in the
    step's sparse Newton solves (:func:`samara_nlp.solve.newton.newton`). If a step fails, its ``otherwise`` steps run from the point before it, in its
    place; if those fail too (or there are none), the recipe stops with the best point reached; if
    ``required`` and the first step fails, with the original start.
    """

    method: str
    problem: str = "full"
    stages: tuple = ()
    set: dict = field(default_factory=dict)
    start: Callable | None = None
    options: dict = field(default_factory=dict)
    transfer: Callable | None = None
    tol: float | None = None
    max_iter: int = 30
    label: str = ""
    otherwise: tuple = ()
    lift: Callable | None = None
    chords: int = 0


@dataclass(frozen=True)
class Refinement:
    """Mesh sequencing: a fine mesh started from the solution one level coarser.

    ``coarser(case)`` gives the coarser case (``None`` at the base mesh);
    ``coarse_start(coarse_system, fine_system)`` its start; ``transfer(coarse_system,
    x, fine_system)`` the fine start from the coarse solution (pure
    interpolation); then the fine system is brought to its solution by ``then``.
    ``between(fine_case)``: where the coarser mesh is only a start for ``fine_case`` and
    has a coarser one itself (an intermediate level), the steps that bring it far
    enough, in place of its whole solution (``None``: it is solved like any other);
    if they fail, it is solved.
    """

    coarser: Callable
    coarse_start: Callable
    transfer: Callable
    then: tuple = ()
    between: Callable | None = None


from .methods import METHODS  # noqa: E402  (the one list; kept importable from here)
CHAIN_METHODS = ("newton", "scan", "inner_outer", "homotopy", "ipopt")


@dataclass(frozen=True)
class SolveHints:
    """How a model's equilibria are best reached; read by ``samara_nlp.solve``.

    ``chain``: the order of methods ``solve(method="auto")`` tries (from
    :data:`CHAIN_METHODS`; a method whose hint is missing is skipped);
    ``start``: the steps from the estimate to a first solution, run when no
    start is given; ``refinement``: mesh sequencing, tried before ``start``.
    """

    inner: InnerProblem | None = None
    spin: SpinBalance | None = None
    # the spin balance whose reduced slope is the stability criterion of a model without dynamics
    # (default ``spin``; :mod:`samara_nlp.solve.stability`)
    stability: SpinBalance | None = None
    scan: Scan | None = None
    scan2d: Scan2D | None = None
    start: tuple = ()
    refinement: Refinement | None = None
    chain: tuple = ("newton", "scan", "inner_outer", "homotopy", "ipopt")

    @property
    def spin_stability(self) -> SpinBalance | None:
        return self.stability if self.stability is not None else self.spin

    def __post_init__(self):
        bad = [m for m in self.chain if m not in CHAIN_METHODS]
        if bad:
            raise ValueError(f"unknown solve method {bad[0]!r} in a model's chain (known: {', '.join(CHAIN_METHODS)})")

    def replace(self, **kw) -> "SolveHints":
        return replace(self, **kw)


# ---------------------------------------------------------------------------- the model
@dataclass
class ModelSpec:
    name: str
    title: str
    parameters: Sequence[ParamSpec]
    options: Sequence[OptionSpec]
    unknowns: Sequence[UnknownSpec]
    outputs: Sequence[str]
    build: Callable  # build(case) -> EquilibriumSystem (with its SolveHints)
    citation: str = ""
    profile_x: str | None = None       # the station coordinate of the distributions table
    plot: Callable | None = None       # plot(case, system, solution, out): the model's own figure
    # model variants `samara validate --score` compares with the case files as written: {label: overrides}
    scores: dict = field(default_factory=dict)
    # overrides under which central differences resolve the model's smoothed switches (a wider smoothing, a
    # small mesh): the generic derivative test of every model checks the graph's Jacobians there
    derivative_check: dict = field(default_factory=dict)
    # rotary_coefficients(case) -> (Function(alpha, w, beta, p) -> (totals[6], parts[n x 6]), p, part names):
    # a spinning airplane's six coefficients on a rotary balance (``samara coefficients``)
    rotary_coefficients: Callable | None = None
    shown_outputs: tuple = ()          # the outputs `samara roots` and `samara continue` show by default
    # trajectory(table, dynamic_system, equilibrium_outputs or None) -> (table with added columns, summary dict):
    # a model's reading of a simulated trajectory (flight stages, ...), used by `samara simulate`
    trajectory: Callable | None = None
    # check(case): raise CaseError for values each inside its own bounds but impossible together (an inertia
    # no body has, a c.g. outside the body); build calls it, and so do the commands that change values
    # without building (show, the target of continue, the points of sweep): samara_nlp.core.case.check_case
    check: Callable | None = None
    # notes(case, outputs) -> [text]: what a converged solution's values say that the user asked otherwise (a
    # start option aimed at one mode that landed on another); `samara solve` prints them
    notes: Callable | None = None
    start_options: tuple = ()          # options that choose only the start of a solve, not its equations

    def parameter(self, name: str) -> ParamSpec | None:
        for p in self.parameters:
            if p.name == name:
                return p
        return None

    def option(self, name: str) -> OptionSpec | None:
        for o in self.options:
            if o.name == name:
                return o
        return None

    def unknown(self, name: str) -> UnknownSpec | None:
        for u in self.unknowns:
            if u.name == name:
                return u
        return None

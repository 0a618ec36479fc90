"""Samara-wing decelerator of [decelerator-FE] (seed 000): finite-element
fabric wing, centerbody and tip mass in steady lunar descent.

See :mod:`.model` for the equations and the system, :mod:`.components` for
the element kernels it is assembled from (on the frozen
:class:`.structure.Structure`), :mod:`.start` for the initial estimate and
the homotopy that reaches the solution from it, :mod:`.plots` for the figures.
"""
import numpy as np

from samara_nlp.core import ModelSpec

from .model import HOMOTOPY, OPTIONS, OUTPUTS, PARAMETERS, STRIP_COLUMNS, UNKNOWNS, check, template
from .plots import plot
from .start import _structure, estimate, hints, to_outer


def build(case):
    """The case's system (its structure's graph, built once) with the case's parameters and the seed-style
    estimate as its start."""
    check(case)
    Nc, Ns, cp = _structure(case)
    o = case.options
    outer = o["outer_unknowns"]
    t = template(Nc, Ns, cp, outer, o["section.table"], o["fabric.weights"], o["fabric.membrane"],
                 o["tip_mass.inertia"])
    values = {n: case.get(n, 0.0) for n in t.p_names if n not in HOMOTOPY}
    values.update({n: 1.0 for n in HOMOTOPY})
    p0 = np.array([values[n] for n in t.p_names])
    return t.replace(p0=p0, x0=to_outer(estimate(case), outer), case=case, hints=hints(outer))


# `samara validate --score`: the seed's own formulation at its mesh (its equal weights, tension-only cords, no
# hem), and this model's default at the mesh the mesh study calls converged (docs/decelerator.md)
SEED_REPRODUCTION = {"fabric.membrane": "cord_net", "fabric.weights": "seed", "fabric.compressive_stiffness_ratio": 0,
                     "mesh.strips": 10, "mesh.chord_nodes": 5}
CONVERGED_MESH = {"mesh.strips": 80, "mesh.chord_nodes": 40}
SCORES = {"seed reproduction (10x5, equal weights)": SEED_REPRODUCTION,
          "default, converged mesh (80x40)": CONVERGED_MESH}

MODEL = ModelSpec(
    name="decelerator",
    title="Samara-wing decelerator: finite-element fabric wing, centerbody and tip mass",
    parameters=PARAMETERS, options=OPTIONS, unknowns=UNKNOWNS, outputs=OUTPUTS, build=build,
    citation="[decelerator-FE] Formulations, Method of Solution, Results of Computations",
    profile_x="span_position_m", plot=plot, scores=SCORES, check=check,
    # the tension-only switch smoothed over a strain of 1e-3 instead of 1e-7, which difference quotients cannot resolve
    derivative_check={"mesh.strips": 3, "mesh.chord_nodes": 3, "fabric.slack_strain_width": 1e-3},
)

__all__ = ["MODEL", "template", "STRIP_COLUMNS", "SCORES", "SEED_REPRODUCTION", "CONVERGED_MESH"]

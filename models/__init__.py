"""The physics: one subpackage per seeded system, each exposing ``MODEL``
(a :class:`samara_nlp.core.spec.ModelSpec` whose ``build(case)`` returns an
:class:`samara_nlp.core.system.EquilibriumSystem`). Installed as
``samara_nlp.models``; tables live in ``models/data/``."""
from __future__ import annotations

import importlib
from pathlib import Path

DATA = Path(__file__).resolve().parent / "data"

# model name (as written in case files) -> module
REGISTRY = {
    "samara_seed": "samara_nlp.models.samara_seed",
    "decelerator": "samara_nlp.models.decelerator",
    "spinning_airplane": "samara_nlp.models.spinning_airplane",
    "samara_controls": "samara_nlp.models.samara_controls",
    "samara_drop": "samara_nlp.models.samara_controls.drop",     # the drop lives beside the blade it shares
}


def get_model(name: str):
    if name not in REGISTRY:
        text = repr(name)           # cut as core's messages are: a 300 000-character name was a 300 kB line
        text = text if len(text) <= 60 else f"{text[:60]}... ({len(str(name))} characters)"
        raise KeyError(f"a known model ({', '.join(sorted(REGISTRY))}), not {text}")
    return importlib.import_module(REGISTRY[name]).MODEL


def model_names():
    return sorted(REGISTRY)

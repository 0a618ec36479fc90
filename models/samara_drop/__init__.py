"""The unsteady drop of [samara-dyn] (``samara_drop``): the controls model's rigid blade with
the monocopter model's dynamic inflow per annulus. It lives beside the blade it shares,
in :mod:`samara_nlp.models.samara_controls.drop`."""
from ..samara_controls.drop import MODEL

__all__ = ["MODEL"]

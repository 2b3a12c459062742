"""The ``graspopt`` command (:func:`main`); ``python -m graspopt.cli`` runs it too."""

from .main import main

__all__ = ["main"]

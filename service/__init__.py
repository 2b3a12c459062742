"""graspopt REST service: a thin FastAPI layer over :mod:`solver`."""

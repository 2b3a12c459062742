"""A grasp's force program as embedded C for real-time controllers (docs/export.md): its maps
(:mod:`.maps`), the C it writes (:mod:`.ccode`), and the export and its check (:mod:`.export`).
Named for the idea, so that ``graspopt.solver.export`` stays the function."""

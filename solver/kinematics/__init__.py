"""The grasp's geometry as matrices: ``G``, ``J``, ``K`` from the geometry form or a URDF
(pinocchio), and the drawn scene (docs/method.md, conventions)."""

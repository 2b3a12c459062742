"""Pictures of a grasp (:mod:`.grasp`: PNG and SVG, the ``plots`` extra) and the 3-D scene the viewer
page draws (:mod:`.scene`)."""

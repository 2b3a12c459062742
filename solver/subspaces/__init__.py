"""The decomposition of the internal forces into active ``E`` and preload ``P`` (Bicchi's
Propositions 1–2), and the ``analysis`` block built on it (docs/method.md, the decomposition)."""

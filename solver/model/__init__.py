"""What goes in and what comes out: the grasp spec and its checks, the error tree, the shipped
examples, JSON text, and the result models (docs/spec.md, docs/results.md)."""

"""The force optimisation over the active coordinates: the problem stated, assembled as a cone
program, solved by a backend, diagnosed when infeasible, compiled for reuse (docs/method.md)."""

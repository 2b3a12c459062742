"""The benchmarks' harnesses behind ``graspopt bench``: each method timed beside the straightforward
alternative and the bare solver, in one run (:mod:`.timing`), reported as ratios."""

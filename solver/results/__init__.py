"""From a solution to what a result reports: the numbers read off it, the contacts' margins,
the validity report and the sentences (docs/results.md)."""

"""Sweeps on Ray Tune: a TOML file names the trainer, the space, the evaluation, the resources.

`spec` reads and checks the file and expands its trials, `trial` trains and evaluates one
(resumable, Ray-free), `runner` schedules them on Ray Tune (local or a cluster) and
writes the results, `results` aggregates over seeds (median, bootstrap interval),
`plots` draws the figure, `frontier_runs` trains the comfort frontier's DDPG grid. Ray is
the optional extra ``suspensionlab[sweep]``; nothing here imports it (or torch) at import
time.
"""

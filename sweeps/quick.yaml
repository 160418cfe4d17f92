# A small example sweep (docs/sweeps.md): 2 parameters x 2 values x 2 seeds = 8 runs of the IO-board
# demo (20 s of sim time each; the whole sweep takes seconds).
#   vtb sweep sweeps/quick.yaml --out out/quick --jobs 2
# The demo's counter reports the rms of the summed signal (count.rms), ranked smallest first. The
# smaller random-walk step wins, and with it the offset 1.5, not 0: with seeds 1 and 2 the walk
# (times the gain) drifts below zero, so the constant +1.5 moves the sum towards zero (count.rms
# 1.32 mean over the seeds, against 1.48 without the offset).
description: IO-board demo — random-walk step size and constant offset against the rms of the summed signal
scenario: ../scenarios/board-demo.yaml
duration: 20            # seconds of sim time per run (the scenario's own duration is 20 too)
seeds: [1, 2]           # every parameter set runs once per seed
timeout: 60             # wall seconds per run before the worker is killed
rank: {metric: count.rms, goal: min}
parameters:
  grid:
    walk.sigma: [0.05, 0.2]
    offset.value: [0.0, 1.5]

# What is wrong: a 90 degree pan (1800 steps of 0.05 degrees at 1 step/s) takes 1800 s,
# longer than the whole run may last (max_time 600 s).
name: Slow pan
grid: {cols: 20, rows: 15, cell: 0.2}
robot:
  pan_step: 0.05
  pan_rate: 1  # <- problem
  max_time: 600
  scans: [{start: [4, 4], heading: 0}]

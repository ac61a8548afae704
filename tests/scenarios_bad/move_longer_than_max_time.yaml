# What is wrong: one move (1 cell = 0.2 m at 1 mm/s) takes 200 s, longer than the
# whole run may last (max_time 100 s): the run could not stop in time.
name: Slow base
grid: {cols: 20, rows: 15, cell: 0.2}
robot:
  speed: 0.001  # <- problem
  max_time: 100
  scans: [{start: [4, 4], heading: 0}]

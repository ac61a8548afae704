# What is wrong: a speed of 1e-9 m/s (one move of a cell would take 2e8 s); a robot
# drives at least 1 mm/s.
name: Snail
grid: {cols: 20, rows: 15, cell: 0.2}
robot:
  speed: 1e-9  # <- problem
  scans: [{start: [4, 4], heading: 0}]

# What is wrong: one step (4 cells) is longer than the safety distance (3 cells).
name: Long step
grid: {cols: 20, rows: 15, cell: 0.2}
robot:
  step: 4  # <- problem
  safety: 3
  scans: [{start: [4, 4], heading: 0}]

# What is wrong: a start point with one coordinate.
name: One coordinate
grid: {cols: 20, rows: 15, cell: 0.2}
robot:
  scans:
    - {start: [4], heading: 0}  # <- problem

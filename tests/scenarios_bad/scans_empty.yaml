# What is wrong: an empty list of scans.
name: No scans
grid: {cols: 20, rows: 15, cell: 0.2}
robot:
  scans: []  # <- problem

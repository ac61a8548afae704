# What is wrong: the scan starts outside the room (x = 30 in a 20-cell grid).
name: Start outside
grid: {cols: 20, rows: 15, cell: 0.2}
robot:
  scans:
    - start: [30, 5]  # <- problem
      heading: 0

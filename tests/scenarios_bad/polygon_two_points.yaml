# What is wrong: an obstacle's polygon has only two points.
name: Two-point polygon
grid: {cols: 20, rows: 15, cell: 0.2}
room:
  obstacles:
    - name: line
      polygon: [[10, 5], [12, 5]]  # <- problem

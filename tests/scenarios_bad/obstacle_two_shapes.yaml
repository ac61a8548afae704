# What is wrong: an obstacle gives both a polygon and a rect.
name: Two shapes
grid: {cols: 20, rows: 15, cell: 0.2}
room:
  obstacles:
    - name: box  # <- problem
      polygon: [[10, 5], [12, 5], [12, 7]]
      rect: {x: 10, y: 5, w: 2, h: 2}
